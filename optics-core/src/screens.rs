//! Power-law phase and amplitude error screens (issue 4). Being written.
