"""MuJoCo simulation: scene, robot, trajectories, controller and the synthetic participant."""
