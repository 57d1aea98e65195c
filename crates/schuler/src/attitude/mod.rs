//! Attitude algebra (seed §3.7.5, Fig. 3.20): rotation vectors, unit quaternions (Hamilton,
//! scalar first), direction cosine matrices and Z-Y-X Euler angles, with every conversion, and
//! the Bortz noncommutative rate vector (Eq. 3.30).
