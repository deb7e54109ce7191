//! Actuator DMs with influence functions (issue 3). Not yet written.
