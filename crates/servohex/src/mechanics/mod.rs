//! Mechanics of the platform: RM, NM, LM and the full-coordinate reference DAE.
