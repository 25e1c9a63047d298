"""etop's models: the paper's flow MIP in Pyomo and the route-based exact solver."""
