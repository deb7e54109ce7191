//! coronagraph (to be written)
