//! Fourier sine/cosine DM mode sets for the SCC interaction matrix (issue 5). Not yet written.
