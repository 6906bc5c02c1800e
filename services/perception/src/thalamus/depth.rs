//! Depth: the Kinect's raw 11-bit disparity as metres along the optical axis, and each pixel as
//! a point in skeleton space. The depth image is registered to the colour image (the driver's
//! registration, or the world's rendering), so pixel (u, v) of both shows one surface, and the
//! colour camera's intrinsics place it.

use bica_hw::camera::{self, Intrinsics};
use glam::Vec3;

/// Raw values: 11 bits.
const RAW_VALUES: usize = 2048;

/// Depth in metres per pixel, 0 where the Kinect has no reading.
pub struct DepthImage {
    intrinsics: Intrinsics,
    /// `raw_to_metres` of every raw value, 0 for none: one lookup a pixel.
    table: Vec<f32>,
    /// Metres per pixel, row-major; 0 for no reading.
    pub z: Vec<f32>,
    /// Per column, the point's x over its depth: `(cx - u - 0.5) / fx`. The ray through a pixel
    /// is fixed by the camera, so a point costs two multiplications, not two divisions.
    ray_x: Vec<f32>,
    /// Per row, the point's y over its depth.
    ray_y: Vec<f32>,
}

/// One row of a depth image, to place its pixels' points.
#[derive(Clone, Copy)]
pub struct Row<'a> {
    z: &'a [f32],
    ray_x: &'a [f32],
    ray_y: f32,
}

impl Row<'_> {
    /// The point behind column `u` of this row, or `None` without a reading (or past the row).
    #[inline]
    pub fn point(&self, u: usize) -> Option<Vec3> {
        let z = *self.z.get(u)?;
        (z > 0.0).then(|| Vec3::new(self.ray_x[u] * z, self.ray_y * z, z))
    }
}

impl DepthImage {
    /// An image for a camera with these intrinsics, with no readings yet.
    pub fn new(intrinsics: Intrinsics) -> Self {
        let table = (0..RAW_VALUES as u16)
            .map(|raw| camera::raw_to_metres(raw).unwrap_or(0.0))
            .collect();
        let i = intrinsics;
        Self {
            intrinsics,
            table,
            z: vec![0.0; i.width * i.height],
            ray_x: (0..i.width)
                .map(|u| (i.cx - (u as f32 + 0.5)) / i.fx)
                .collect(),
            ray_y: (0..i.height)
                .map(|v| (i.cy - (v as f32 + 0.5)) / i.fy)
                .collect(),
        }
    }

    /// Converts one frame of raw values (row-major, this image's size), allocating nothing. A
    /// value beyond 11 bits counts as no reading.
    ///
    /// # Errors
    /// The buffer's length when it is not `width * height` values.
    pub fn convert(&mut self, raw: &[u16]) -> Result<(), usize> {
        if raw.len() != self.z.len() {
            return Err(raw.len());
        }
        for (z, &r) in self.z.iter_mut().zip(raw) {
            *z = self.table.get(usize::from(r)).copied().unwrap_or(0.0);
        }
        Ok(())
    }

    /// The intrinsics the points are placed with.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Metres at column `u`, row `v`, or `None` where there is no reading or outside the image.
    pub fn metres(&self, u: usize, v: usize) -> Option<f32> {
        if u >= self.intrinsics.width || v >= self.intrinsics.height {
            return None;
        }
        let z = self.z[v * self.intrinsics.width + u];
        (z > 0.0).then_some(z)
    }

    /// The skeleton-space point behind pixel (u, v) (its centre), or `None` without a reading.
    pub fn point(&self, u: usize, v: usize) -> Option<Vec3> {
        if u >= self.intrinsics.width {
            return None;
        }
        self.row(v)?.point(u)
    }

    /// Row `v`, to place its points one after another, or `None` past the image.
    #[inline]
    pub fn row(&self, v: usize) -> Option<Row<'_>> {
        let w = self.intrinsics.width;
        Some(Row {
            z: self.z.get(v * w..(v + 1) * w)?,
            ray_x: &self.ray_x,
            ray_y: *self.ray_y.get(v)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bica_hw::camera::RGB;

    #[test]
    fn a_raw_value_becomes_burrus_metres() {
        let mut d = DepthImage::new(RGB);
        let mut raw = vec![camera::NO_READING; RGB.width * RGB.height];
        // raw 800: 1 / (800 * -0.0030711016 + 3.3309495161) = 1 / 0.8740682 = 1.14408 m
        raw[0] = 800;
        // raw 4000 is beyond 11 bits: no reading, not a panic
        raw[1] = 4000;
        d.convert(&raw).unwrap();
        let z = d.metres(0, 0).unwrap();
        assert!((z - 1.144_08).abs() < 1e-4, "{z}");
        assert_eq!(d.metres(1, 0), None);
        assert_eq!(d.metres(2, 0), None, "2047: no reading");
        assert_eq!(d.metres(RGB.width, 0), None, "outside the image");
        assert_eq!(d.convert(&raw[1..]), Err(raw.len() - 1));
    }

    #[test]
    fn a_pixels_point_lies_on_its_ray_at_its_depth() {
        let mut d = DepthImage::new(RGB);
        let mut raw = vec![camera::NO_READING; RGB.width * RGB.height];
        // pixel (100, 400): left of and below the centre (328.9, 267.5)
        let (u, v) = (100, 400);
        raw[v * RGB.width + u] = 700;
        d.convert(&raw).unwrap();
        let p = d.point(u, v).unwrap();
        let z = camera::raw_to_metres(700).unwrap();
        assert_eq!(p.z, z);
        // by hand: x = (cx - u - 0.5) z / fx, y = (cy - v - 0.5) z / fy
        assert!((p.x - (328.9 - 100.5) * z / 529.2).abs() < 1e-5);
        assert!((p.y - (267.5 - 400.5) * z / 525.6).abs() < 1e-5);
        // left of the centre is +x in skeleton space; below is -y
        assert!(p.x > 0.0 && p.y < 0.0);
        // and it projects back onto the pixel's centre
        let px = RGB.project(p).unwrap();
        assert!((px.x - 100.5).abs() < 1e-3 && (px.y - 400.5).abs() < 1e-3);
    }

    #[test]
    fn a_rows_points_are_the_cameras_unprojection() {
        let mut d = DepthImage::new(RGB);
        let raw: Vec<u16> = (0..RGB.width * RGB.height)
            .map(|i| {
                if i % 7 == 0 {
                    camera::NO_READING
                } else {
                    600 + (i % 300) as u16
                }
            })
            .collect();
        d.convert(&raw).unwrap();
        for v in (0..RGB.height).step_by(13) {
            let row = d.row(v).unwrap();
            for u in (0..RGB.width).step_by(11) {
                let i = v * RGB.width + u;
                match camera::raw_to_metres(raw[i]) {
                    None => assert_eq!(row.point(u), None, "{u} {v}"),
                    Some(z) => {
                        let want = RGB.unproject(u as f32 + 0.5, v as f32 + 0.5, z);
                        let got = row.point(u).unwrap();
                        assert!((got - want).abs().max_element() < 1e-6, "{u} {v}");
                        assert_eq!(d.point(u, v), Some(got));
                    }
                }
            }
            assert_eq!(row.point(RGB.width), None);
        }
        assert!(d.row(RGB.height).is_none());
        assert_eq!(d.point(RGB.width, 0), None);
    }
}
