//! Detector models: photon, read, dark and background noise (issue 3). Being written.
