"""Closed loops from the generated functions: polynomials and poles (loops), root loci
(locus), exact rational replays (exact), python-control objects (interop), mode names
(modes), pointing transfer functions (pointing_tf), the tilt loop (tilt), the trim (trim),
gain, phase and delay margins (margins)."""
