//! `meshlam closest` (placeholder until its issue lands).
