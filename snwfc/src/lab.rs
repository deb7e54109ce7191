//! lab: being written.
