//! Import with validation and repair: defect detection on raw arrays, strict and repair modes,
//! OBJ reading and writing.
