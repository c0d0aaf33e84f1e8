//! Python bindings for rprkin.
//!
//! Not yet implemented: the pyo3 bindings are tracked as issue 5. This crate is
//! a workspace member so that the layout is in place.
