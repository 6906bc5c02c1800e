//! The body's behaviour in simulated time.

use super::*;
use bica_hw::dynamixel::drive::{JointSense, MotorCommand};
use bica_hw::dynamixel::virtual_servo::{SITTING, STANDING};
use glam::Vec3;

fn pose_commands(pose: &[u16; 18]) -> [MotorCommand; 18] {
    pose.map(|p| MotorCommand::factory_hold(f64::from(p)))
}

fn body(start: [u16; 18]) -> Body {
    let desc = RobotDescription::embedded().unwrap();
    Body::new(
        &desc,
        &BodyConfig {
            start,
            ..BodyConfig::default()
        },
    )
    .unwrap()
}

/// Runs `seconds` of simulated time with fixed commands.
fn run(b: &mut Body, cmds: &[MotorCommand; 18], seconds: f64) -> [JointSense; 18] {
    let mut senses = [JointSense::default(); 18];
    let n = (seconds / f64::from(b.dt_s())).round() as usize;
    for _ in 0..n {
        b.step(cmds, &mut senses);
    }
    senses
}

#[test]
fn the_embedded_description_is_a_bioloid_of_plausible_mass() {
    let d = RobotDescription::embedded().unwrap();
    assert_eq!(d.links.len(), 19);
    assert_eq!(d.links[d.root].name, "torso");
    let total: f32 = d.links.iter().map(|l| l.mass).sum();
    // ROBOTIS's Type A is about 1.7 kg; with the 0.4 kg Kinect about 2.1
    assert!((1.9..2.3).contains(&total), "{total} kg");
    for (k, j) in d.joints.iter().enumerate() {
        assert_eq!(usize::from(j.servo_id), k + 1);
        assert_eq!(j.name, bica_hw::bioloid::JOINT_NAMES[k]);
    }
    // mirror pairs: the left link is the right one mirrored in the sagittal plane
    for pair in d.joints.chunks(2) {
        let (r, l) = (&pair[0], &pair[1]);
        let (rl, ll) = (&d.links[r.child], &d.links[l.child]);
        assert_eq!(rl.mass, ll.mass, "{}", rl.name);
        let m = Vec3::new(1.0, -1.0, 1.0);
        assert!((rl.com * m - ll.com).length() < 1e-6, "{}", rl.name);
        let rt = Vec3::from(r.origin.translation);
        assert!((rt * m - Vec3::from(l.origin.translation)).length() < 1e-6);
        // a mirrored axis with the servo's angle negated
        assert!((r.axis * m - l.axis).length() < 1e-6, "{}", r.name);
    }
}

#[test]
fn the_official_stance_puts_both_soles_flat_and_symmetric_under_the_torso() {
    let d = RobotDescription::embedded().unwrap();
    for (pose, name) in [(&STANDING, "standing"), (&SITTING, "sitting")] {
        let mut rel = vec![glam::Affine3A::IDENTITY; d.links.len()];
        d.link_poses(&pose.map(f64::from), &mut rel);
        let (r, l) = (d.link("r_foot").unwrap(), d.link("l_foot").unwrap());
        let (rz, lz) = (
            Vec3::from(rel[r].matrix3.z_axis),
            Vec3::from(rel[l].matrix3.z_axis),
        );
        // both soles parallel (within a degree and a half: 666 is not quite 1023 - 358)
        assert!(rz.angle_between(lz).to_degrees() < 1.5, "{name}");
        // the feet point ahead, in the torso's sagittal direction
        let (rx, lx) = (
            Vec3::from(rel[r].matrix3.x_axis),
            Vec3::from(rel[l].matrix3.x_axis),
        );
        assert!(rx.x > 0.95 && lx.x > 0.95, "{name}: {rx} {lx}");
        // the torso leans forward of the soles' normal by a few degrees only
        let lean = rz.angle_between(Vec3::Z).to_degrees();
        assert!(
            lean < 16.0,
            "{name}: torso {lean} deg from the soles' normal"
        );
        assert!(rz.x < 0.0 || lean < 1.0, "{name}: leaning back {rz}");
        // symmetric: the left foot is the right one mirrored
        let (rp, lp) = (
            Vec3::from(rel[r].translation),
            Vec3::from(rel[l].translation),
        );
        assert!(
            (rp * Vec3::new(1.0, -1.0, 1.0) - lp).length() < 0.004,
            "{name}: {rp} {lp}"
        );
        assert!(rp.y < -0.02 && lp.y > 0.02, "{name}: right foot right");
    }
}

#[test]
fn with_torque_on_it_stands_ten_seconds_without_drifting() {
    let mut b = body(STANDING);
    let cmds = pose_commands(&STANDING);
    run(&mut b, &cmds, 0.5);
    let s0 = b.status();
    run(&mut b, &cmds, 10.0);
    let s1 = b.status();
    let drift = (s1.torso_position - s0.torso_position).truncate().length();
    eprintln!("standing: {s0:?} -> {s1:?}, drift {drift} m");
    assert!(!s1.fallen && s1.falls == 0, "{s1:?}");
    assert!(drift < 0.005, "drifted {drift} m");
    assert!((s1.torso_height_m - s0.torso_height_m).abs() < 0.005);
    assert!((s1.torso_tilt_deg - s0.torso_tilt_deg).abs() < 1.0);
    assert!(s1.torso_tilt_deg < 20.0, "{s1:?}");
    // the joints hold the stance within the servos' compliance
    for (k, p) in b.joint_positions().iter().enumerate() {
        assert!(
            (p - f64::from(STANDING[k])).abs() < 12.0,
            "servo {}: {p}",
            k + 1
        );
    }
}

#[test]
fn starting_from_sitting_it_sits_still() {
    let mut b = body(SITTING);
    let cmds = pose_commands(&SITTING);
    run(&mut b, &cmds, 0.5);
    let s0 = b.status();
    run(&mut b, &cmds, 5.0);
    let s1 = b.status();
    eprintln!("sitting: {s0:?} -> {s1:?}");
    assert!(!s1.fallen && s1.falls == 0, "{s1:?}");
    // a deep squat, its weight near the heels: it creeps by about a millimetre a second
    assert!((s1.torso_position - s0.torso_position).length() < 0.01);
    assert!((s1.torso_tilt_deg - s0.torso_tilt_deg).abs() < 2.0);
    let standing = body(STANDING).status();
    assert!(s1.torso_height_m < standing.torso_height_m - 0.03);
}

#[test]
fn with_torque_off_it_collapses_and_the_fall_is_reported() {
    let mut b = body(STANDING);
    run(&mut b, &pose_commands(&STANDING), 0.5);
    let h0 = b.status().torso_height_m;
    let mut limp = pose_commands(&STANDING);
    for c in &mut limp {
        c.torque_on = false;
    }
    let senses = run(&mut b, &limp, 3.0);
    let s = b.status();
    eprintln!("limp: {h0} -> {s:?}");
    assert!(s.fallen && s.falls == 1, "{s:?}");
    assert!(s.torso_height_m < h0 * 0.5, "{h0} -> {}", s.torso_height_m);
    assert!(senses.iter().all(|s| s.effort_nm == 0.0));
}

#[test]
fn a_bad_hip_goal_or_a_sudden_lean_makes_it_fall() {
    // the hips swung far back (the torso thrown forward)
    let mut b = body(STANDING);
    run(&mut b, &pose_commands(&STANDING), 0.5);
    let mut bad = pose_commands(&STANDING);
    bad[10].goal = 100.0;
    bad[11].goal = 923.0;
    run(&mut b, &bad, 3.0);
    assert!(b.status().fallen, "{:?}", b.status());
    assert_eq!(b.status().falls, 1);
    // the ankles tipped fast: a sudden lean
    let mut b = body(STANDING);
    run(&mut b, &pose_commands(&STANDING), 0.5);
    let mut lean = pose_commands(&STANDING);
    lean[14].goal = 447.0;
    lean[15].goal = 576.0;
    run(&mut b, &lean, 3.0);
    assert!(b.status().fallen, "{:?}", b.status());
}

#[test]
fn an_arm_held_out_loads_its_shoulder_more_than_one_hanging() {
    let mut b = body(STANDING);
    let mut cmds = pose_commands(&STANDING);
    // right arm held out sideways, horizontal (shoulder roll at the servo's middle; pitch
    // -90 degrees puts the roll axis horizontal, ahead); the left one hanging straight down
    // (pitch and roll at -90 degrees, mirrored)
    cmds[0].goal = 511.5 - 307.0;
    cmds[2].goal = 511.5;
    cmds[1].goal = 511.5 + 307.0;
    cmds[3].goal = 511.5 + 307.0;
    let senses = run(&mut b, &cmds, 2.0);
    let mut avg = [0.0f64; 18];
    let mut s = senses;
    for _ in 0..200 {
        b.step(&cmds, &mut s);
        for k in 0..18 {
            avg[k] += s[k].effort_nm.abs() / 200.0;
        }
    }
    eprintln!(
        "shoulder roll load: out {} N m, hanging {} N m",
        avg[2], avg[3]
    );
    assert!(!b.status().fallen);
    assert!(avg[2] > 3.0 * avg[3], "out {} hanging {}", avg[2], avg[3]);
    // the arm out: its mass times its reach, about 0.16 kg * 0.07 m * 9.81 = 0.11 N m
    assert!((0.05..0.3).contains(&avg[2]), "{}", avg[2]);
}

#[test]
fn the_same_commands_give_bit_identical_joints() {
    let go = || {
        let mut b = body(STANDING);
        let mut cmds = pose_commands(&STANDING);
        cmds[0].goal = 600.0;
        cmds[12].goal = 200.0;
        cmds[13].goal = 823.0;
        run(&mut b, &cmds, 1.5);
        b.joint_positions().map(f64::to_bits)
    };
    assert_eq!(go(), go());
}

#[test]
fn the_camera_looks_ahead_from_the_head_and_feels_gravity() {
    let b = body(STANDING);
    let cam = b.camera_pose(0.0);
    let ahead = Vec3::from(cam.matrix3.z_axis);
    let up = Vec3::from(cam.matrix3.y_axis);
    let left = Vec3::from(cam.matrix3.x_axis);
    assert!(ahead.x > 0.9 && up.z > 0.9 && left.y > 0.9, "{cam:?}");
    let h = cam.translation.z;
    assert!((0.3..0.5).contains(&h), "camera {h} m up");
    // tilted up: the view rises by the tilt
    let up10 = Vec3::from(b.camera_pose(10.0).matrix3.z_axis);
    let rise = up10.z.asin().to_degrees() - ahead.z.asin().to_degrees();
    assert!((rise - 10.0).abs() < 0.01, "{rise}");
    // at rest the accelerometer reads gravity's reaction along the camera's up
    let a = b.accelerometer(0.0);
    assert!((a.length() - 9.81).abs() < 1e-3 && a.y > 9.0, "{a}");
}

#[test]
fn the_camera_sits_where_the_robot_description_mounts_it() {
    // perception turns what it sees into pointing targets by bica_hw's mount: the world's
    // camera must be the same, relative to the torso, at every tilt
    let b = body(STANDING);
    let mount = bica_hw::pointing::KinectMount::embedded();
    let root = RobotDescription::embedded().unwrap().root;
    for tilt in [-27.0, -5.0, 0.0, 12.5, 27.0] {
        let world = b.link_pose(root).inverse() * b.camera_pose(tilt);
        let hw = mount.torso_from_skeleton(tilt);
        for p in [Vec3::ZERO, Vec3::Z, Vec3::new(0.3, -0.2, 1.1)] {
            let (a, c) = (world.transform_point3(p), hw.transform_point3(p));
            assert!((a - c).length() < 1e-5, "tilt {tilt}: {a} {c}");
        }
    }
}

#[test]
fn primitives_cover_every_shape_with_its_link_label() {
    let b = body(STANDING);
    let mut out = Vec::new();
    b.primitives(&mut out);
    let d = b.description();
    let n: usize = d.links.iter().map(|l| l.shapes.len()).sum();
    assert_eq!(out.len(), n);
    // the soles lie on the floor
    let soles: Vec<_> = out
        .iter()
        .filter(|p| matches!(p.label, crate::geometry::Label::Robot(i) if d.links[usize::from(i)].name.ends_with("foot")))
        .collect();
    assert!(!soles.is_empty());
    assert!(out.iter().all(|p| p.pose.translation.z > -0.001));
    out.clear();
    b.primitives(&mut out);
    assert_eq!(out.len(), n, "appends to a cleared buffer, no more");
}

#[test]
fn a_broken_description_is_refused_by_name() {
    let text = bica_hw::bioloid::EMBEDDED_URDF;
    let cases = [
        (
            text.replacen("<mass value=\"0.0120\"/>", "<mass value=\"-1\"/>", 1),
            "r_shoulder",
            "mass",
        ),
        (
            text.replacen(
                "<collision name=\"sole\"><origin xyz=\"0 0 -0.0277\"/><geometry><box size=\"0.101 0.061 0.009\"/>",
                "<collision name=\"sole\"><origin xyz=\"0 0 -0.0277\"/><geometry><mesh filename=\"foot.stl\"/>",
                1,
            ),
            "r_foot",
            "boxes",
        ),
        (
            text.replacen("<child link=\"r_forearm\"/>", "<child link=\"r_hand\"/>", 1),
            "r_elbow",
            "r_hand",
        ),
        (
            text.replacen("<axis xyz=\"0 -1 0\"/>", "<axis xyz=\"0 0 0\"/>", 1),
            "r_shoulder_pitch",
            "axis",
        ),
        (text.replacen("r_knee", "r_kneecap", 1), "r_knee", "missing"),
    ];
    for (t, name, why) in cases {
        assert_ne!(t, text, "{name}: the case changed nothing");
        let e = RobotDescription::from_urdf("mine.urdf", &t)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mine.urdf") && e.contains(name) && e.contains(why),
            "{e}"
        );
    }
    let desc = RobotDescription::embedded().unwrap();
    let bad = BodyConfig {
        dt_s: 0.0,
        ..BodyConfig::default()
    };
    assert!(Body::new(&desc, &bad).is_err());
    let mut start = STANDING;
    start[4] = 2000;
    let e = Body::new(
        &desc,
        &BodyConfig {
            start,
            ..BodyConfig::default()
        },
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("servo 5"), "{e}");
}

/// Plays a page of the official motion file through bica-motor's player, then holds its end
/// for `hold_s`; the lowest torso height seen.
fn play(
    b: &mut Body,
    file: &std::sync::Arc<bica_motor::mtn::MotionFile>,
    name: &str,
    hold_s: f64,
) -> f32 {
    let page = file.page_named(name).unwrap().number;
    let mut from = [512.0; bica_motor::mtn::SLOTS];
    for (k, p) in b.joint_positions().iter().enumerate() {
        from[k + 1] = *p;
    }
    let mut player = bica_motor::motion::Player::new(file, page, from).unwrap();
    let mut cmds = pose_commands(&STANDING);
    let mut senses = [JointSense::default(); 18];
    let dt = f64::from(b.dt_s());
    let mut lowest = f32::INFINITY;
    let mut after = 0.0;
    while after < hold_s {
        let f = player.advance(dt);
        for (k, c) in cmds.iter_mut().enumerate() {
            c.goal = f.positions[k + 1];
        }
        b.step(&cmds, &mut senses);
        lowest = lowest.min(b.status().torso_height_m);
        if f.done {
            after += dt;
        }
        assert!(b.sim_time_s() < 60.0, "{name} never ended");
    }
    lowest
}

#[test]
fn it_sits_down_and_stands_up_with_the_official_pages() {
    let text = include_str!("../../../robot/bio_prm_humanoidtypea_en.mtn");
    let file = std::sync::Arc::new(
        bica_motor::mtn::MotionFile::parse("bio_prm_humanoidtypea_en.mtn", text).unwrap(),
    );
    let mut b = body(STANDING);
    run(&mut b, &pose_commands(&STANDING), 0.5);
    let standing = b.status();
    play(&mut b, &file, "Sit down", 1.5);
    let sitting = b.status();
    play(&mut b, &file, "Stand up", 1.5);
    let again = b.status();
    eprintln!("stand {standing:?}\nsit {sitting:?}\nstand again {again:?}");
    assert!(
        !sitting.fallen && !again.fallen && again.falls == 0,
        "{again:?}"
    );
    assert!(sitting.torso_height_m < standing.torso_height_m - 0.03);
    assert!((again.torso_height_m - standing.torso_height_m).abs() < 0.01);
    assert!((again.torso_tilt_deg - standing.torso_tilt_deg).abs() < 3.0);
    // it stayed where it was
    assert!(
        (again.torso_position - standing.torso_position)
            .truncate()
            .length()
            < 0.02
    );
}
