//! End-to-end properties of the spec pipeline.
