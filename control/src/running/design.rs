//! Running gait design (book §9.5, §9.8.2.4) on the SQP of `crate::design::nlp`.
