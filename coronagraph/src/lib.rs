//! # coronagraph (issue 4): being written.
