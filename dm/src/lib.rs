//! dm (to be written)
