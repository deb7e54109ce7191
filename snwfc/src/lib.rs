//! snwfc (to be written)
