//! Cooperative coevolution (CCEA with difference rewards) and the zero-shot weight sweep.
