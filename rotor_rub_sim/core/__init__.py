"""Pure physics core: FE model, contact laws, integrator. Imports no ROS."""
