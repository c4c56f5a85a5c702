//! Spatial queries: a BVH over the faces for closest-point and ray queries.
