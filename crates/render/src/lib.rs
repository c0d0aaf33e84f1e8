//! Off-screen renderer for rprkin.
//!
//! Not yet implemented: the wgpu renderer is tracked as issue 3. This crate is
//! a workspace member so that the layout is in place.
