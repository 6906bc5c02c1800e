//! Pictures of the rendered frames for people to look at (`bica world render`): the colour image,
//! the depth image colour-mapped with a legend, and a skeleton drawn over the colour image.
//!
//! Files are written only as their owner's (mode 0600), created new or truncating an existing
//! regular file, never through a symbolic link at the path.

use bica_hw::camera;
use bica_shm_types::kinect::{JointId, tracking};
use glam::Vec2;
use std::io::{BufWriter, Write};
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// Rows added below the depth image for its legend.
pub const DEPTH_LEGEND_ROWS: usize = 30;

/// What went wrong writing a picture.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// The image's buffer does not match its size.
    #[error("a {width}x{height} image needs {expected} values, got {got}")]
    Size {
        /// Width asked for.
        width: usize,
        /// Height asked for.
        height: usize,
        /// Values that size needs.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The file could not be created or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// Something other than a regular file is at the path (a link, a directory, a device).
    #[error("{path}: not a regular file; refusing to write through it")]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
    /// The PNG encoder failed.
    #[error("{path}: PNG encoding: {source}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// Why.
        source: png::EncodingError,
    },
}

/// Writes 8-bit RGB (`w * h * 3` bytes, row-major) as a PNG.
pub fn write_rgb_png(path: &Path, rgb: &[u8], w: usize, h: usize) -> Result<(), PictureError> {
    check_size(rgb.len(), w, h, 3)?;
    write_png(path, rgb, w, h)
}

/// Writes raw depth (`w * h` 11-bit disparities) as a colour-mapped PNG: each reading's metres
/// on a reversed viridis map (a perceptually uniform map; near yellow, far deep blue-violet),
/// black for no reading, with a legend of [`DEPTH_LEGEND_ROWS`] rows below (0.8-4 m, ticks
/// each metre). The picture is `w x (h + DEPTH_LEGEND_ROWS)`.
pub fn write_depth_png(path: &Path, raw: &[u16], w: usize, h: usize) -> Result<(), PictureError> {
    check_size(raw.len(), w, h, 1)?;
    let rows = h + DEPTH_LEGEND_ROWS;
    let mut rgb = vec![0u8; w * rows * 3];
    for (px, &r) in rgb.chunks_exact_mut(3).zip(raw) {
        if let Some(z) = camera::raw_to_metres(r) {
            px.copy_from_slice(&depth_colour(z));
        }
    }
    legend(&mut rgb[w * h * 3..], w);
    write_png(path, &rgb, w, rows)
}

/// The colour of a depth on the map (metres, clamped to 0.8-4 m).
pub fn depth_colour(z: f32) -> [u8; 3] {
    let t =
        ((z - camera::MIN_DEPTH_M) / (camera::MAX_DEPTH_M - camera::MIN_DEPTH_M)).clamp(0.0, 1.0);
    viridis(1.0 - t)
}

/// Viridis (matplotlib's perceptually uniform map) at `t` in 0..1, interpolated between nine
/// of its colours.
fn viridis(t: f32) -> [u8; 3] {
    const KEYS: [[f32; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [72.0, 40.0, 120.0],
        [62.0, 74.0, 137.0],
        [49.0, 104.0, 142.0],
        [38.0, 130.0, 142.0],
        [31.0, 158.0, 137.0],
        [53.0, 183.0, 121.0],
        [109.0, 205.0, 89.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t.clamp(0.0, 1.0) * (KEYS.len() - 1) as f32;
    let i = (x as usize).min(KEYS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (KEYS[i], KEYS[i + 1]);
    [0, 1, 2].map(|k| (a[k] + (b[k] - a[k]) * f).round() as u8)
}

/// The legend: the map across the width from 0.8 m (left) to 4 m, ticks and labels each metre.
fn legend(strip: &mut [u8], w: usize) {
    let span = camera::MAX_DEPTH_M - camera::MIN_DEPTH_M;
    let col_of = |z: f32| ((z - camera::MIN_DEPTH_M) / span * (w.max(2) - 1) as f32) as usize;
    for col in 0..w {
        let z = camera::MIN_DEPTH_M + span * col as f32 / (w.max(2) - 1) as f32;
        let c = depth_colour(z);
        for row in 2..12 {
            strip[(row * w + col) * 3..][..3].copy_from_slice(&c);
        }
    }
    for metres in 1..=4 {
        let col = col_of(metres as f32).min(w.saturating_sub(1));
        for row in 12..16 {
            strip[(row * w + col) * 3..][..3].copy_from_slice(&[255; 3]);
        }
        let label = [b'0' + metres as u8, b'm'];
        let x = col.saturating_sub(6).min(w.saturating_sub(16));
        for (k, &ch) in label.iter().enumerate() {
            glyph(strip, w, DEPTH_LEGEND_ROWS, x + k * 8, 17, ch);
        }
    }
}

/// Draws a 3x5 glyph (digits and 'm') at twice its size, white, top-left at (x, y).
fn glyph(rgb: &mut [u8], w: usize, h: usize, x: usize, y: usize, ch: u8) {
    // rows of 3 bits, most significant on the left
    let rows: [u8; 5] = match ch {
        b'0' => [7, 5, 5, 5, 7],
        b'1' => [2, 6, 2, 2, 7],
        b'2' => [7, 1, 7, 4, 7],
        b'3' => [7, 1, 7, 1, 7],
        b'4' => [5, 5, 7, 1, 1],
        b'5' => [7, 4, 7, 1, 7],
        b'6' => [7, 4, 7, 5, 7],
        b'7' => [7, 1, 1, 1, 1],
        b'8' => [7, 5, 7, 5, 7],
        b'9' => [7, 5, 7, 1, 7],
        b'm' => [0, 6, 7, 5, 5],
        _ => [0; 5],
    };
    for (r, bits) in rows.iter().enumerate() {
        for c in 0..3 {
            if bits & (4 >> c) == 0 {
                continue;
            }
            for (dy, dx) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                let (px, py) = (x + c * 2 + dx, y + r * 2 + dy);
                if px < w && py < h {
                    rgb[(py * w + px) * 3..][..3].copy_from_slice(&[255; 3]);
                }
            }
        }
    }
}

/// The Kinect SDK's bones between its 20 joints.
pub const BONES: [(JointId, JointId); 19] = {
    use JointId::*;
    [
        (HipCenter, Spine),
        (Spine, ShoulderCenter),
        (ShoulderCenter, Head),
        (ShoulderCenter, ShoulderLeft),
        (ShoulderLeft, ElbowLeft),
        (ElbowLeft, WristLeft),
        (WristLeft, HandLeft),
        (ShoulderCenter, ShoulderRight),
        (ShoulderRight, ElbowRight),
        (ElbowRight, WristRight),
        (WristRight, HandRight),
        (HipCenter, HipLeft),
        (HipLeft, KneeLeft),
        (KneeLeft, AnkleLeft),
        (AnkleLeft, FootLeft),
        (HipCenter, HipRight),
        (HipRight, KneeRight),
        (KneeRight, AnkleRight),
        (AnkleRight, FootRight),
    ]
};

const GREEN: [u8; 3] = [40, 230, 40];
const YELLOW: [u8; 3] = [245, 220, 20];

/// A skeleton's joints in the colour image's pixels, with their tracking states, as
/// [`draw_skeleton`] takes them; a joint the camera cannot project is at (-1, -1), off the image.
pub fn joint_pixels(s: &bica_shm_types::kinect::Skeleton) -> Vec<(Vec2, u32)> {
    s.joints
        .iter()
        .map(|j| {
            let px = camera::RGB
                .project(glam::Vec3::from_array(j.position))
                .unwrap_or(Vec2::splat(-1.0));
            (px, j.state)
        })
        .collect()
}

/// Draws a skeleton over an RGB image: `joints_px` are the 20 joints in [`JointId`] order, in
/// pixels, with their tracking states. Bones between two tracked joints are green, bones with
/// an inferred end yellow; bones with an untracked end, and untracked joints, are not drawn.
/// Points off the image are clipped; a buffer of the wrong size is left alone.
pub fn draw_skeleton(rgb: &mut [u8], w: usize, h: usize, joints_px: &[(Vec2, u32)]) {
    if rgb.len() != w * h * 3 || w == 0 || h == 0 {
        return;
    }
    let joint = |id: JointId| joints_px.get(id as usize).copied();
    for (a, b) in BONES {
        let (Some((pa, sa)), Some((pb, sb))) = (joint(a), joint(b)) else {
            continue;
        };
        let colour = match (sa, sb) {
            (tracking::TRACKED, tracking::TRACKED) => GREEN,
            (tracking::TRACKED | tracking::INFERRED, tracking::TRACKED | tracking::INFERRED) => {
                YELLOW
            }
            _ => continue,
        };
        line(rgb, w, h, pa, pb, colour);
    }
    for &(p, state) in joints_px.iter().take(20) {
        let colour = match state {
            tracking::TRACKED => GREEN,
            tracking::INFERRED => YELLOW,
            _ => continue,
        };
        if !p.is_finite() {
            continue;
        }
        for dy in -2..=2 {
            for dx in -2..=2 {
                put(rgb, w, h, p.x + dx as f32, p.y + dy as f32, colour);
            }
        }
    }
}

fn put(rgb: &mut [u8], w: usize, h: usize, x: f32, y: f32, colour: [u8; 3]) {
    if x >= 0.0 && y >= 0.0 && x < w as f32 && y < h as f32 {
        let i = (y as usize * w + x as usize) * 3;
        rgb[i..i + 3].copy_from_slice(&colour);
    }
}

/// A line two pixels wide from `a` to `b`, clipped to the image first (Liang-Barsky) so a far
/// point costs nothing.
fn line(rgb: &mut [u8], w: usize, h: usize, a: Vec2, b: Vec2, colour: [u8; 3]) {
    if !(a.is_finite() && b.is_finite()) {
        return;
    }
    let d = b - a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    let (xmax, ymax) = (w as f32 - 1.0, h as f32 - 1.0);
    for (p, q) in [
        (-d.x, a.x),
        (d.x, xmax - a.x),
        (-d.y, a.y),
        (d.y, ymax - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return;
    }
    let (s, e) = (a + d * t0, a + d * t1);
    let steps = (e - s).abs().max_element().ceil().max(1.0) as usize;
    for k in 0..=steps {
        let p = s + (e - s) * (k as f32 / steps as f32);
        for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            put(rgb, w, h, p.x + dx - 0.5, p.y + dy - 0.5, colour);
        }
    }
}

fn check_size(got: usize, width: usize, height: usize, per: usize) -> Result<(), PictureError> {
    let expected = width * height * per;
    let too_big = u32::try_from(width).is_err() || u32::try_from(height).is_err();
    if got != expected || expected == 0 || too_big {
        return Err(PictureError::Size {
            width,
            height,
            expected,
            got,
        });
    }
    Ok(())
}

/// Opens `path` for writing as a private regular file: created 0600 or truncated, never
/// through a link.
fn open_private(path: &Path) -> Result<std::fs::File, PictureError> {
    let io = |source| PictureError::Io {
        path: path.to_owned(),
        error: source,
    };
    let not_a_file = || PictureError::NotAFile {
        path: path.to_owned(),
    };
    // refuse a link, a directory or a device up front (opening a FIFO would block); a link
    // planted after this check is still refused by O_NOFOLLOW
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => return Err(not_a_file()),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io(e)),
    }
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .custom_flags(bica_os::fs::NO_FOLLOW | bica_os::fs::CLOSE_ON_EXEC)
        .open(path)
        .map_err(|e| {
            // O_NOFOLLOW on a link: ELOOP
            if e.raw_os_error() == Some(40) {
                not_a_file()
            } else {
                io(e)
            }
        })?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(not_a_file());
    }
    // an existing file keeps its mode on open: make it private too
    file.set_permissions(std::fs::Permissions::from_mode(0o600))
        .map_err(io)?;
    Ok(file)
}

fn write_png(path: &Path, rgb: &[u8], w: usize, h: usize) -> Result<(), PictureError> {
    let file = open_private(path)?;
    let encode = |source| PictureError::Encode {
        path: path.to_owned(),
        source,
    };
    let mut out = BufWriter::new(file);
    let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(encode)?;
    writer.write_image_data(rgb).map_err(encode)?;
    writer.finish().map_err(encode)?;
    out.flush().map_err(|source| PictureError::Io {
        path: path.to_owned(),
        error: source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    #[test]
    fn pictures_decode_to_their_size_and_are_private() {
        let dir = tempfile::tempdir().unwrap();
        let (w, h) = (64, 48);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i % 251) as u8).collect();
        let p = dir.path().join("colour.png");
        write_rgb_png(&p, &rgb, w, h).unwrap();
        let (dw, dh, data) = decode(&p);
        assert_eq!((dw as usize, dh as usize), (w, h));
        assert_eq!(data, rgb);
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);

        // depth: a near, a far and a missing reading
        let mut raw = vec![camera::NO_READING; w * h];
        raw[0] = camera::metres_to_raw(0.9);
        raw[1] = camera::metres_to_raw(3.8);
        let d = dir.path().join("depth.png");
        // an existing world-readable file is truncated and made private
        std::fs::write(&d, b"old").unwrap();
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o644)).unwrap();
        write_depth_png(&d, &raw, w, h).unwrap();
        let (dw, dh, data) = decode(&d);
        assert_eq!((dw as usize, dh as usize), (w, h + DEPTH_LEGEND_ROWS));
        let mode = std::fs::metadata(&d).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let (near, far, none) = (&data[0..3], &data[3..6], &data[6..9]);
        assert_eq!(none, [0, 0, 0]);
        // near is warm (yellow: red and green high, little blue), far cool (blue over red)
        assert!(near[0] > 200 && near[2] < 100, "{near:?}");
        assert!(far[2] > far[1] && far[2] > 60, "{far:?}");

        assert!(matches!(
            write_rgb_png(&p, &rgb[1..], w, h),
            Err(PictureError::Size { .. })
        ));
    }

    #[test]
    fn a_planted_link_is_refused_and_its_target_kept() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, b"keep me").unwrap();
        let p = dir.path().join("colour.png");
        std::os::unix::fs::symlink(&victim, &p).unwrap();
        let rgb = vec![0u8; 4 * 4 * 3];
        let e = write_rgb_png(&p, &rgb, 4, 4).unwrap_err();
        assert!(matches!(e, PictureError::NotAFile { .. }), "{e}");
        assert!(e.to_string().contains("colour.png"));
        assert_eq!(std::fs::read(&victim).unwrap(), b"keep me");
        // a dangling link too (create would otherwise make its target)
        let dangling = dir.path().join("depth.png");
        std::os::unix::fs::symlink(dir.path().join("nowhere"), &dangling).unwrap();
        assert!(write_depth_png(&dangling, &[0; 16], 4, 4).is_err());
        assert!(!dir.path().join("nowhere").exists());
        // a directory at the path
        let sub = dir.path().join("sub.png");
        std::fs::create_dir(&sub).unwrap();
        assert!(write_rgb_png(&sub, &rgb, 4, 4).is_err());
    }

    #[test]
    fn skeletons_draw_tracked_green_inferred_yellow_and_skip_untracked() {
        let (w, h) = (100, 100);
        let mut rgb = vec![0u8; w * h * 3];
        let mut joints = [(Vec2::new(50.0, 50.0), tracking::TRACKED); 20];
        // a vertical spine: hip centre at row 80, spine 60, shoulder centre 40, head 20
        joints[JointId::HipCenter as usize].0 = Vec2::new(50.0, 80.0);
        joints[JointId::Spine as usize].0 = Vec2::new(50.0, 60.0);
        joints[JointId::ShoulderCenter as usize].0 = Vec2::new(50.0, 40.0);
        joints[JointId::Head as usize] = (Vec2::new(50.0, 20.0), tracking::INFERRED);
        // the left arm goes far off the image; the right hand is not tracked
        joints[JointId::ShoulderLeft as usize].0 = Vec2::new(30.0, 40.0);
        joints[JointId::ElbowLeft as usize].0 = Vec2::new(-1e9, 40.0);
        joints[JointId::ShoulderRight as usize].0 = Vec2::new(70.0, 40.0);
        joints[JointId::ElbowRight as usize].0 = Vec2::new(90.0, 40.0);
        joints[JointId::WristRight as usize].0 = Vec2::new(90.0, 10.0);
        joints[JointId::HandRight as usize] = (Vec2::new(90.0, 0.0), tracking::NOT_TRACKED);
        draw_skeleton(&mut rgb, w, h, &joints);
        let at = |x: usize, y: usize| &rgb[(y * w + x) * 3..][..3];
        assert_eq!(at(50, 70), GREEN, "hip to spine");
        assert_eq!(at(50, 30), YELLOW, "shoulders to the inferred head");
        assert_eq!(at(10, 40), GREEN, "clipped toward the far elbow");
        assert_eq!(at(90, 5), [0, 0, 0], "to the untracked hand: omitted");
        assert_eq!(at(5, 90), [0, 0, 0]);
        // a wrong-sized buffer is left alone
        let mut small = vec![0u8; 10];
        draw_skeleton(&mut small, w, h, &joints);
        assert!(small.iter().all(|&b| b == 0));
    }
}
