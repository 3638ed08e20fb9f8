"""What is emitted from the model: the function specs (names, orders,
guards), the flight controller's spec, their documentation, the derivation
report, and the build that writes ``generated/`` (``make derive``)."""
