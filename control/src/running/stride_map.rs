//! The closed-form stride map of running (book 9.31–9.44).
