"""quad_control: the geometric SE(3) controller and mixer (pure core); controller node."""
