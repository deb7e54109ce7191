//! Obstructed pupils with spiders (the GPI pupil) and Lyot stops: see issue 4. Not yet written.
