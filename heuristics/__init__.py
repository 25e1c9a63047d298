"""etop's heuristics: GA, ACO and PSO as the paper designs them, OR-Tools routing, greedy."""
