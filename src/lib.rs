//! gaitcap
