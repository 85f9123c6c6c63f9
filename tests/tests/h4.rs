//! H4 numeric battery (placeholder replaced below).
