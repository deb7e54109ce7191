//! # wfs (issue 3): being written.
