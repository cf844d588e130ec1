//! The flight phase (book 3.79–3.85).
