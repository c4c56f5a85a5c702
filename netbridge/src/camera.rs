//! Camera files: JSON (or an npz / safetensors file with the same keys) describing a
//! [`meshcore::raster::Camera`]: `fx`, `fy`, `cx`, `cy`, `width`, `height` (pixels), `R` (3 x 3,
//! row-major, world to camera) and `t` (3), in the OpenCV convention (x right, y down, z
//! forward); optional `"convention": "opengl"` (x right, y up, z backward, as OpenGL and
//! Blender write extrinsics), `"projection": "orthographic"` and `near` (default 1e-6).
//!
//! ```
//! let text = r#"{"fx": 500, "fy": 500, "cx": 256, "cy": 256, "width": 512, "height": 512,
//!                "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 3]}"#;
//! let cam = netbridge::camera::camera_from_json(text).unwrap();
//! assert_eq!(cam.to_camera([0.0, 0.0, 0.0]), [0.0, 0.0, 3.0]);
//! ```

use crate::tensor::read_tensors;
use meshcore::raster::{Camera, Projection};
use std::path::Path;

/// Why a camera file could not be used; the message names the key.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// A key is missing or has the wrong form.
    #[error("{0}")]
    Invalid(String),
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: usize,
    height: usize,
    #[serde(rename = "R")]
    rotation: [[f64; 3]; 3],
    t: [f64; 3],
    convention: Option<String>,
    projection: Option<String>,
    near: Option<f64>,
}

fn build(c: CameraFile) -> Result<Camera, CameraError> {
    let mut cam = Camera::pinhole(c.fx, c.fy, c.cx, c.cy, c.width, c.height);
    match c.convention.as_deref() {
        None | Some("opencv") => {
            cam.rotation = c.rotation;
            cam.translation = c.t;
        }
        Some("opengl") => cam = cam.with_opengl_extrinsics(c.rotation, c.t),
        Some(other) => {
            return Err(CameraError::Invalid(format!(
                "convention: expected \"opencv\" or \"opengl\", got {other:?}"
            )))
        }
    }
    match c.projection.as_deref() {
        None | Some("perspective") => {}
        Some("orthographic") => cam.projection = Projection::Orthographic,
        Some(other) => {
            return Err(CameraError::Invalid(format!(
                "projection: expected \"perspective\" or \"orthographic\", got {other:?}"
            )))
        }
    }
    if let Some(n) = c.near {
        cam.near = n;
    }
    Ok(cam)
}

/// A camera from JSON text.
pub fn camera_from_json(text: &str) -> Result<Camera, CameraError> {
    let c: CameraFile =
        serde_json::from_str(text).map_err(|e| CameraError::Invalid(format!("camera: {e}")))?;
    build(c)
}

/// Reads a camera file: JSON, or a tensor file (`.npz`, `.safetensors`) with the same keys
/// (`convention` and `projection` are JSON only).
pub fn read_camera(path: &Path) -> Result<Camera, CameraError> {
    let name = path.display().to_string();
    if crate::tensor::TensorFormat::of_path(path).is_none() {
        let text = std::fs::read_to_string(path).map_err(|source| CameraError::Io {
            path: name.clone(),
            source,
        })?;
        return camera_from_json(&text).map_err(|e| CameraError::Invalid(format!("{name}: {e}")));
    }
    let t = read_tensors(path).map_err(|e| CameraError::Invalid(e.to_string()))?;
    let get = |k: &str, n: usize| -> Result<Vec<f64>, CameraError> {
        let a = t
            .require(k)
            .map_err(|e| CameraError::Invalid(e.to_string()))?;
        let v = a
            .to_f64_vec()
            .map_err(|e| CameraError::Invalid(format!("{name}: {k}: {e}")))?;
        if v.len() != n {
            return Err(CameraError::Invalid(format!(
                "{name}: {k}: {} values, expected {n}",
                v.len()
            )));
        }
        Ok(v)
    };
    let one = |k: &str| get(k, 1).map(|v| v[0]);
    let size = |k: &str| -> Result<usize, CameraError> {
        let x = one(k)?;
        if x.fract() != 0.0 || !(1.0..=32768.0).contains(&x) {
            return Err(CameraError::Invalid(format!(
                "{name}: {k}: {x} is not a size in 1..=32768"
            )));
        }
        Ok(x as usize)
    };
    let r = get("R", 9)?;
    let tr = get("t", 3)?;
    build(CameraFile {
        fx: one("fx")?,
        fy: one("fy")?,
        cx: one("cx")?,
        cy: one("cy")?,
        width: size("width")?,
        height: size("height")?,
        rotation: [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]],
        t: [tr[0], tr[1], tr[2]],
        convention: None,
        projection: None,
        near: t
            .get("near")
            .and_then(|a| a.to_f64_vec().ok())
            .and_then(|v| v.first().copied()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opengl_extrinsics_flip_y_and_z_and_bad_keys_are_named() {
        let gl = r#"{"fx": 1, "fy": 1, "cx": 0, "cy": 0, "width": 4, "height": 4,
                     "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, -3], "convention": "opengl"}"#;
        let cam = camera_from_json(gl).unwrap();
        // OpenGL looks down -z: a point at z = -3 in front of a camera at the origin ... here
        // the camera is 3 units behind the origin, so the origin is 3 ahead in OpenCV terms.
        assert_eq!(cam.to_camera([0.0, 0.0, 0.0]), [0.0, 0.0, 3.0]);
        assert_eq!(cam.to_camera([0.0, 1.0, 0.0])[1], -1.0);
        let e = camera_from_json(r#"{"fx": 1}"#).unwrap_err().to_string();
        assert!(e.contains("missing field"), "{e}");
        let e = camera_from_json(&gl.replace("opengl", "directx"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("convention"), "{e}");
    }
}
