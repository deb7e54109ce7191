//! pupil (to be written)
