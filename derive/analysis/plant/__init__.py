"""The spacecraft and its environment: the typed records (types), the spacecraft files
(config), the environmental torques (environment), equilibria (equilibrium)."""
