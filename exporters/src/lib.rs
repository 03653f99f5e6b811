//! gaitcap-exporters (being written)
