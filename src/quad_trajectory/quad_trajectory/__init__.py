"""quad_trajectory: minimum-snap piecewise polynomials (pure core) and the trajectory server."""
