//! `bica perception watch`: what the running perception daemon makes of the camera, read from
//! its percept stream (and the Kinect stream, for the picture): a line per interval, and with
//! `--plot` the annotated view: the colour image with each object's classes at its place, the
//! tracked skeleton, the pointing ray to the object pointed at, the gesture, the face and the
//! latest answer.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use bica_rt_config::SystemConfig;
use bica_runtime::Ipc;
use bica_shm_types::kinect::{JointId, RGB_HEIGHT, RGB_WIDTH};
use bica_shm_types::percept::NONE;
use bica_shm_types::task::{Colour, Gesture, Shape};
use bica_shm_types::{KinectFrame, PerceptFrame};
use bica_world::render::pictures;
use plotters::prelude::*;

fn name_of<T>(id: u32, from: fn(u32) -> Option<T>, name: fn(T) -> &'static str) -> &'static str {
    from(id).map_or("?", name)
}

fn gesture(id: u32) -> &'static str {
    if id == NONE {
        return "none";
    }
    name_of(id, Gesture::from_id, Gesture::name)
}

/// One object's label: "green cube 0.93".
fn object_label(o: &bica_shm_types::percept::ObjectPercept) -> String {
    format!(
        "{} {} {:.2}",
        name_of(o.colour_class, Colour::from_id, Colour::name),
        name_of(o.shape_class, Shape::from_id, Shape::name),
        o.confidence
    )
}

/// The latest answer, or that there is none yet.
fn answer_text(p: &PerceptFrame) -> String {
    if p.answer == 0 {
        return "no answer yet".to_owned();
    }
    format!(
        "answer {} to request {}: asked {}, made {}, {:.2} s, error {:.0}, TF {}",
        p.answer,
        p.answer_request,
        gesture(p.answer_asked),
        if p.answer_gesture == NONE {
            "nothing (time-out)"
        } else {
            gesture(p.answer_gesture)
        },
        p.response_time_s,
        p.gesture_error,
        p.tf_event
    )
}

/// The person now: "clapping (0.63), face shown", or that no one is tracked.
fn person_text(p: &PerceptFrame) -> String {
    if p.gesture == NONE {
        return "no one tracked".to_owned();
    }
    let face = if p.face_present == 1 {
        "shown"
    } else {
        "hidden"
    };
    format!(
        "{} ({:.2}), face {face}",
        gesture(p.gesture),
        p.gesture_probability
    )
}

/// One line of a percept.
pub fn line(p: &PerceptFrame) -> String {
    let n = (p.object_count as usize).min(p.objects.len());
    let objects: Vec<String> = p.objects[..n].iter().map(object_label).collect();
    let person = person_text(p);
    let pointed = if p.attention_object == NONE {
        String::new()
    } else {
        format!(", pointing at object {}", p.attention_object + 1)
    };
    format!(
        "frame {}: {} object(s) [{}] | {person}{pointed} | {} | p {:.2}",
        p.source_seq,
        n,
        objects.join(", "),
        answer_text(p),
        p.performance
    )
}

/// The annotated view of `frame` with percept `p`, as RGB bytes.
pub fn annotate(frame: &KinectFrame, p: &PerceptFrame) -> anyhow::Result<Vec<u8>> {
    let (w, h) = (RGB_WIDTH, RGB_HEIGHT);
    let mut rgb = frame.rgb.to_vec();
    let mut hand = None;
    if let Some(s) = frame.tracked_skeletons().first() {
        let joints = pictures::joint_pixels(s);
        pictures::draw_skeleton(&mut rgb, w, h, &joints);
        // the pointing ray starts at the hand nearer the pointed object
        if let Some(o) = p.objects.get(p.attention_object as usize) {
            let at = glam::Vec2::new(o.location[0], o.location[1]);
            hand = [JointId::HandLeft, JointId::HandRight]
                .into_iter()
                .map(|id| joints[id as usize].0)
                .filter(|px| px.x >= 0.0)
                .min_by(|a, b| a.distance(at).total_cmp(&b.distance(at)))
                .map(|px| (px, at));
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w as u32, h as u32)).into_drawing_area();
        let err = |e| anyhow::anyhow!("{e:?}");
        let white = ("sans-serif", 15).into_font().color(&WHITE);
        let n = (p.object_count as usize).min(p.objects.len());
        for (k, o) in p.objects[..n].iter().enumerate() {
            let at = (o.location[0] as i32, o.location[1] as i32);
            let pointed = k as u32 == p.attention_object;
            let colour = if pointed { RED } else { CYAN };
            root.draw(&Circle::new(at, 14, colour.stroke_width(2)))
                .map_err(err)?;
            root.draw(&Text::new(
                format!("{} {}", k + 1, object_label(o)),
                (at.0 - 40, at.1 + 16),
                white.clone(),
            ))
            .map_err(err)?;
        }
        if let Some((from, to)) = hand {
            root.draw(&PathElement::new(
                vec![(from.x as i32, from.y as i32), (to.x as i32, to.y as i32)],
                RED.stroke_width(2),
            ))
            .map_err(err)?;
        }
        // the text goes along the bottom, where the table's legs are, not over the face
        let top = h as i32 - 44;
        root.draw(&Rectangle::new(
            [(0, top), (w as i32, h as i32)],
            BLACK.mix(0.6).filled(),
        ))
        .map_err(err)?;
        let person = match p.gesture {
            NONE => person_text(p),
            _ => format!("gesture {}", person_text(p)),
        };
        root.draw(&Text::new(person, (6, top + 4), white.clone()))
            .map_err(err)?;
        root.draw(&Text::new(answer_text(p), (6, top + 24), white))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(rgb)
}

/// Prints a line per interval; with `plot`, rewrites the annotated view each time.
pub fn watch(
    config: &SystemConfig,
    count: u64,
    interval_ms: u64,
    plot: Option<&Path>,
    timeout_s: f64,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        timeout_s.is_finite() && timeout_s > 0.0,
        "--timeout-s must be a positive number of seconds, got {timeout_s}"
    );
    anyhow::ensure!(interval_ms > 0, "--interval-ms must be at least 1");
    let ipc = Ipc::new(
        &config.ipc,
        &format!("bica-perception-watch-{}", std::process::id()),
    )?;
    let mut percepts = ipc.subscriber::<PerceptFrame>(config.stream("percept")?)?;
    let mut kinect = match plot {
        Some(_) => Some(ipc.subscriber::<KinectFrame>(config.stream("kinect")?)?),
        None => None,
    };
    // the newest Kinect frame, kept so the picture shows the frame its percept came from
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let (mut printed, mut last_seen) = (0u64, Instant::now());
    loop {
        std::thread::sleep(Duration::from_millis(interval_ms));
        if let Some(k) = kinect.as_mut()
            && let Some(s) = k.latest()?
        {
            bytemuck::bytes_of_mut(&mut *frame).copy_from_slice(bytemuck::bytes_of(s.payload()));
        }
        let Some(sample) = percepts.latest()? else {
            anyhow::ensure!(
                last_seen.elapsed().as_secs_f64() <= timeout_s,
                "no percept for {timeout_s} s on {}: is bica-perception running (bica run)?",
                config.stream("percept")?.service
            );
            continue;
        };
        let p = *sample.payload();
        last_seen = Instant::now();
        outln!("{}", line(&p))?;
        if let Some(path) = plot
            && frame.header.seq > 0
        {
            let rgb = annotate(&frame, &p)?;
            pictures::write_rgb_png(path, &rgb, RGB_WIDTH, RGB_HEIGHT)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        printed += 1;
        if count > 0 && printed >= count {
            return Ok(());
        }
    }
}
