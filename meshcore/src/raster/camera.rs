//! The camera of [`super::rasterize`]: pinhole or orthographic, OpenCV axes.

/// How points are projected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// `u = fx x / z + cx`, `v = fy y / z + cy`.
    Perspective,
    /// `u = fx x + cx`, `v = fy y + cy` (depth is `z`).
    Orthographic,
}

/// A camera: intrinsics in pixels and world-to-camera extrinsics (OpenCV convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Focal lengths and principal point, pixels.
    pub fx: f64,
    /// See `fx`.
    pub fy: f64,
    /// See `fx`.
    pub cx: f64,
    /// See `fx`.
    pub cy: f64,
    /// Image size, pixels.
    pub width: usize,
    /// See `width`.
    pub height: usize,
    /// World-to-camera rotation (row-major).
    pub rotation: [[f64; 3]; 3],
    /// World-to-camera translation.
    pub translation: [f64; 3],
    /// The projection.
    pub projection: Projection,
    /// Points nearer than this (camera z) are clipped away.
    pub near: f64,
}

impl Camera {
    /// A perspective camera at the origin looking along +z.
    pub fn pinhole(fx: f64, fy: f64, cx: f64, cy: f64, width: usize, height: usize) -> Self {
        Camera {
            fx,
            fy,
            cx,
            cy,
            width,
            height,
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
            projection: Projection::Perspective,
            near: 1e-6,
        }
    }

    /// The same camera with extrinsics given in the OpenGL convention (x right, y up, z
    /// backward): converted to OpenCV's by flipping the camera's y and z axes.
    pub fn with_opengl_extrinsics(
        mut self,
        rotation: [[f64; 3]; 3],
        translation: [f64; 3],
    ) -> Self {
        self.rotation = [
            rotation[0],
            rotation[1].map(|x| -x),
            rotation[2].map(|x| -x),
        ];
        self.translation = [translation[0], -translation[1], -translation[2]];
        self
    }

    /// A point in camera coordinates.
    pub fn to_camera(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let t = &self.translation;
        [0, 1, 2].map(|i| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + t[i])
    }

    #[inline]
    pub(crate) fn project(&self, c: [f64; 3]) -> [f64; 2] {
        match self.projection {
            Projection::Perspective => [
                self.fx * c[0] / c[2] + self.cx,
                self.fy * c[1] / c[2] + self.cy,
            ],
            Projection::Orthographic => [self.fx * c[0] + self.cx, self.fy * c[1] + self.cy],
        }
    }
}
