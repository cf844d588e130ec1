//! The compliant ground of book §9.6.1 (9.58), Table 9.2.
