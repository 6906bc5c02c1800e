//! The Kinect v1's optics and encodings, shared by the simulated world that produces frames and
//! the perception that reads them.
//!
//! Facts (see `../shared/SPEC.md`): intrinsics and the raw-disparity conversion are N. Burrus's
//! widely used calibration; the microphone positions were measured by G. Salvi.
//!
//! **Skeleton space** is the Kinect SDK 1.x's camera frame: metres, right-handed, origin at the
//! sensor, +z along the optical axis into the scene, +y up, +x to the camera's left. Images are
//! not mirrored: a point to the camera's left appears at a smaller column `u`.

use glam::{Vec2, Vec3};

/// A pinhole camera's intrinsics, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length along the image's columns.
    pub fx: f32,
    /// Focal length along the image's rows.
    pub fy: f32,
    /// Principal point, column.
    pub cx: f32,
    /// Principal point, row.
    pub cy: f32,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
}

/// The colour camera (640x480). Depth frames are registered to it, so they share these.
pub const RGB: Intrinsics = Intrinsics {
    fx: 529.2,
    fy: 525.6,
    cx: 328.9,
    cy: 267.5,
    width: 640,
    height: 480,
};

/// The infrared (depth) camera before registration.
pub const IR: Intrinsics = Intrinsics {
    fx: 594.2,
    fy: 591.0,
    cx: 339.3,
    cy: 242.7,
    width: 640,
    height: 480,
};

/// Nearest depth the Kinect reports in its default mode, metres.
pub const MIN_DEPTH_M: f32 = 0.8;
/// Farthest depth it reports, metres.
pub const MAX_DEPTH_M: f32 = 4.0;
/// The raw value for "no reading".
pub const NO_READING: u16 = bica_shm_types::kinect::DEPTH_NO_READING;
/// Burrus's conversion: z = 1 / (d * DISPARITY_SCALE + DISPARITY_OFFSET).
pub const DISPARITY_SCALE: f64 = -0.003_071_101_6;
/// See [`DISPARITY_SCALE`].
pub const DISPARITY_OFFSET: f64 = 3.330_949_516_1;
/// Where the infrared camera sits relative to the colour camera, along skeleton-space x (metres):
/// about 2.5 cm to one side.
pub const IR_CAMERA_X_M: f32 = -0.025;
/// Where the infrared projector sits relative to the colour camera, along skeleton-space x: the
/// projector and the IR camera are about 7.5 cm apart, the colour camera between them.
pub const IR_PROJECTOR_X_M: f32 = 0.050;
/// The tilt motor's range, degrees.
pub const TILT_RANGE_DEG: (f32, f32) = (-27.0, 27.0);

/// A tilt angle as the motor can hold it: clamped to [`TILT_RANGE_DEG`], level (0) when not
/// finite.
pub fn clamp_tilt_deg(deg: f32) -> f32 {
    if deg.is_finite() {
        deg.clamp(TILT_RANGE_DEG.0, TILT_RANGE_DEG.1)
    } else {
        0.0
    }
}
/// The four microphones' positions along skeleton-space x (metres), channels 1-4.
pub const MIC_X_M: [f32; 4] = [0.113, -0.036, -0.076, -0.113];
/// Speed of sound in a room at about 20 degrees C, m/s.
pub const SPEED_OF_SOUND_M_S: f32 = 343.0;

impl Intrinsics {
    /// Where a skeleton-space point projects (pixels; may lie outside the image), or `None` for a
    /// point on or behind the camera's plane.
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        if p.z <= 1e-6 {
            return None;
        }
        Some(Vec2::new(
            self.cx - self.fx * p.x / p.z,
            self.cy - self.fy * p.y / p.z,
        ))
    }

    /// The skeleton-space point at depth `z` (metres along the optical axis) behind pixel (u, v).
    pub fn unproject(&self, u: f32, v: f32, z: f32) -> Vec3 {
        Vec3::new((self.cx - u) * z / self.fx, (self.cy - v) * z / self.fy, z)
    }

    /// Whether a pixel position lies inside the image.
    pub fn contains(&self, px: Vec2) -> bool {
        px.x >= 0.0 && px.y >= 0.0 && px.x < self.width as f32 && px.y < self.height as f32
    }
}

/// The depth in metres of a raw 11-bit disparity value, or `None` for no reading (2047, or a
/// value outside the valid range).
pub fn raw_to_metres(raw: u16) -> Option<f32> {
    if raw >= NO_READING {
        return None;
    }
    let inv = f64::from(raw) * DISPARITY_SCALE + DISPARITY_OFFSET;
    if inv <= 0.0 {
        return None;
    }
    let z = (1.0 / inv) as f32;
    (MIN_DEPTH_M..=MAX_DEPTH_M).contains(&z).then_some(z)
}

/// The raw disparity the Kinect reports for a surface at `z` metres: the nearest integer
/// disparity (the encoding's quantisation), or [`NO_READING`] outside 0.8-4 m.
pub fn metres_to_raw(z: f32) -> u16 {
    if !(MIN_DEPTH_M..=MAX_DEPTH_M).contains(&z) {
        return NO_READING;
    }
    let d = ((1.0 / f64::from(z)) - DISPARITY_OFFSET) / DISPARITY_SCALE;
    // the valid range maps to about 678..1003, inside 11 bits
    (d.round() as u16).min(NO_READING - 1)
}

/// The depth step between neighbouring raw values at `z` metres: the Kinect's depth resolution
/// there (about 2 mm at 0.8 m, 5 cm at 4 m).
pub fn quantisation_m(z: f32) -> f32 {
    let raw = metres_to_raw(z);
    match (raw_to_metres(raw), raw_to_metres(raw + 1)) {
        (Some(a), Some(b)) => (b - a).abs(),
        _ => (f64::from(z).powi(2) * -DISPARITY_SCALE) as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_disparity_round_trips_within_its_quantisation() {
        for i in 0..=320 {
            let z = 0.8 + i as f32 * 0.01;
            let raw = metres_to_raw(z);
            assert!((678..=1003).contains(&raw), "{z} m -> {raw}");
            let back = raw_to_metres(raw).unwrap();
            assert!(
                (back - z).abs() <= quantisation_m(z) / 2.0 + 1e-4,
                "{z} -> {raw} -> {back}"
            );
        }
        assert_eq!(metres_to_raw(0.5), NO_READING);
        assert_eq!(metres_to_raw(4.5), NO_READING);
        assert_eq!(raw_to_metres(NO_READING), None);
        assert_eq!(raw_to_metres(0), None);
        // the resolution worsens with the square of the distance
        assert!(quantisation_m(0.8) < 0.003 && quantisation_m(3.9) > 0.04);
    }

    #[test]
    fn projection_follows_skeleton_space() {
        let c = RGB;
        let centre = c.project(Vec3::new(0.0, 0.0, 2.0)).unwrap();
        assert!((centre - Vec2::new(c.cx, c.cy)).length() < 1e-4);
        // left of the camera and above it: smaller column, smaller row
        let p = c.project(Vec3::new(0.2, 0.1, 2.0)).unwrap();
        assert!(p.x < c.cx && p.y < c.cy);
        let back = c.unproject(p.x, p.y, 2.0);
        assert!((back - Vec3::new(0.2, 0.1, 2.0)).length() < 1e-5);
        assert_eq!(c.project(Vec3::new(0.0, 0.0, -1.0)), None);
        // the colour camera's field of view is about 62 x 49 degrees
        let h = 2.0 * (c.width as f32 / 2.0 / c.fx).atan().to_degrees();
        assert!((55.0..65.0).contains(&h), "{h}");
    }
}
