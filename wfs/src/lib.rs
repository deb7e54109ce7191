//! wfs (to be written)
