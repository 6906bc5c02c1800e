use bica_hw::camera::{Intrinsics, RGB};
use bica_shm_types::kinect::{JointId, KinectFrame, tracking};
use bica_shm_types::percept::NONE;
use bica_shm_types::task::{Asker, Game, Gesture, TaskRequest};
use glam::{Affine3A, Vec3};

use super::body::{face_front, two_link};
use super::gestures::reach_time;
use super::profiles::{figures, response_cv};
use super::*;
use crate::scene::{Profile, Scene};

fn scene_with(person: &str) -> Scene {
    Scene::from_toml("test", &format!("[[people]]\n{person}\n")).unwrap()
}

fn child(profile: &str, seated: bool) -> (Scene, Person) {
    let s = scene_with(&format!(
        "role = \"child\"\nprofile = \"{profile}\"\nposition = [1.8, 0.0]\nseated = {seated}\n"
    ));
    let p = Person::new(&s.people[0], &s, 11);
    (s, p)
}

fn request(n: u32, game: Game, gesture: Gesture, object: Option<u32>, asker: Asker) -> TaskRequest {
    TaskRequest {
        request: n,
        game: game.id(),
        gesture: gesture.id(),
        object: object.unwrap_or(NONE),
        asker: asker.id(),
        timeout_ms: 12_000,
        ..TaskRequest::none()
    }
}

fn j(p: &Person, id: JointId) -> Vec3 {
    p.joints_world()[id as usize]
}

/// A child who always does what is asked, doing `g`, evaluated once the posture is reached.
fn perform(g: Gesture, seated: bool, object: Option<u32>) -> (Scene, Person) {
    let (s, mut p) = child("teacher", seated);
    let r = request(1, Game::JustImitate, g, object, Asker::Teacher);
    let mut t = 0.5;
    p.update(t, Some(&r));
    while p.answer().is_none() && t < 10.0 {
        t += 0.05;
        p.update(t, Some(&r));
    }
    let a = p.answer().expect("answered");
    assert!(a.correct && a.gesture == g);
    p.update(a.onset_s + f64::from(reach_time(g)) + 0.05, Some(&r));
    assert_eq!(p.gesture(), g, "still holding it");
    (s, p)
}

fn head_top(p: &Person) -> Vec3 {
    p.head_pose()
        .transform_point3(Vec3::new(0.0, 0.0, p.proportions().head_radii.z))
}

#[test]
fn a_child_has_a_4_to_6_year_olds_proportions() {
    let (_, standing) = child("normal", false);
    let (s, seated) = child("normal", true);
    let top = head_top(&standing).z;
    assert!((1.0..=1.15).contains(&top), "stands {top} m tall");
    let pr = standing.proportions();
    let ratio = 2.0 * pr.head_radii.z / top;
    assert!(
        (1.0 / 6.0..=1.0 / 5.0).contains(&ratio),
        "head {ratio} of the height"
    );
    let (hs, hsit) = (
        j(&standing, JointId::HipCenter).z,
        j(&seated, JointId::HipCenter).z,
    );
    let seat = s.people[0].chair.as_ref().unwrap().seat_height;
    assert!((0.5..0.65).contains(&hs), "standing hips {hs}");
    assert!(
        hsit > seat && hsit < seat + 0.15,
        "seated hips {hsit} over a {seat} m seat"
    );
    // seated, the knees are about at hip height and the feet on the floor
    let knee = j(&seated, JointId::KneeLeft);
    assert!((knee.z - (hsit - pr.hip_drop)).abs() < 0.1, "knee {knee}");
    for f in [JointId::AnkleLeft, JointId::AnkleRight] {
        assert!((j(&seated, f).z - pr.ankle_height).abs() < 0.01);
        assert!((j(&standing, f).z - pr.ankle_height).abs() < 0.01);
    }
    // the head sits above the shoulders, the shoulders apart by about 24 cm
    let sw = (j(&standing, JointId::ShoulderLeft) - j(&standing, JointId::ShoulderRight)).length();
    assert!((0.2..0.28).contains(&sw), "{sw}");
    // segment lengths hold in every gesture
    for g in Gesture::ALL {
        let (_, p) = perform(*g, true, Some(0));
        let d = |a, b| (j(&p, a) - j(&p, b)).length();
        assert!((d(JointId::ShoulderLeft, JointId::ElbowLeft) - pr.upper_arm).abs() < 1e-4);
        assert!((d(JointId::ElbowRight, JointId::WristRight) - pr.forearm).abs() < 1e-4);
        assert!((d(JointId::HipLeft, JointId::KneeLeft) - pr.thigh).abs() < 1e-4);
        assert!((d(JointId::KneeRight, JointId::AnkleRight) - pr.shin).abs() < 1e-4);
    }
}

#[test]
fn the_inverse_kinematics_reaches_and_stretches() {
    let (m, e) = two_link(Vec3::ZERO, Vec3::new(0.2, 0.0, 0.1), 0.18, 0.145, Vec3::Z);
    assert!((e - Vec3::new(0.2, 0.0, 0.1)).length() < 1e-5);
    assert!((m.length() - 0.18).abs() < 1e-5 && ((e - m).length() - 0.145).abs() < 1e-5);
    assert!(m.z > 0.05, "bends toward the hint");
    // beyond reach: straight, on the line
    let (m, e) = two_link(Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), 0.18, 0.145, Vec3::Z);
    assert!(m.y.abs() < 1e-6 && m.z.abs() < 1e-4 && (e.x - 0.325).abs() < 1e-5);
}

#[test]
fn every_gesture_reaches_its_defining_posture() {
    for seated in [true, false] {
        let (_, p) = perform(Gesture::ArmsUp, seated, None);
        let top = head_top(&p).z;
        for h in [JointId::HandLeft, JointId::HandRight] {
            assert!(
                j(&p, h).z > top + 0.05,
                "arms up: {h:?} at {} under {top}",
                j(&p, h)
            );
        }

        let (_, p) = perform(Gesture::HideFace, seated, None);
        let face = p.head_pose().transform_point3(face_front(p.proportions()));
        let out = p.head_pose().transform_vector3(Vec3::X);
        for h in [JointId::HandLeft, JointId::HandRight] {
            let d = j(&p, h) - face;
            assert!(
                d.length() < 0.05,
                "hide face: {h:?} {} cm off",
                d.length() * 100.0
            );
            assert!(d.dot(out) > 0.0, "in front of the face");
        }

        let (_, p) = perform(Gesture::ShowHead, seated, None);
        let top = head_top(&p);
        for h in [JointId::HandLeft, JointId::HandRight] {
            let d = (j(&p, h) - top).length();
            assert!(d < 0.07, "show head: {h:?} {d} m from the top");
        }

        let (_, p) = perform(Gesture::ShowChest, seated, None);
        let torso = p.posed().torso;
        let sc = j(&p, JointId::ShoulderCenter);
        let chest = sc + torso * Vec3::new(p.proportions().torso_radii.x, 0.0, -0.10);
        for h in [JointId::HandLeft, JointId::HandRight] {
            let d = (j(&p, h) - chest).length();
            assert!(d < 0.07, "show chest: {h:?} {d} m from the chest");
        }

        let (_, p) = perform(Gesture::Salute, seated, None);
        let brow = p
            .head_pose()
            .transform_point3(Vec3::new(0.085, -0.03, 0.045));
        let d = (j(&p, JointId::HandRight) - brow).length();
        assert!(d < 0.06, "salute: right hand {d} m from the brow");
        assert!(
            j(&p, JointId::HandLeft).z < j(&p, JointId::Spine).z,
            "left arm down"
        );

        let (_, p) = perform(Gesture::ShowLeg, seated, None);
        let (al, ar) = (j(&p, JointId::AnkleLeft), j(&p, JointId::AnkleRight));
        let (lifted, other, side) = if al.z > ar.z {
            (al, ar, 0)
        } else {
            (ar, al, 1)
        };
        assert!(
            lifted.z > other.z + 0.1,
            "show leg: ankle {lifted} over {other}"
        );
        let facing = p.posed().pelvis * Vec3::X;
        assert!((lifted - other).dot(facing) > 0.1, "lifted forward");
        let (knee, elbow, hand) = if side == 0 {
            (JointId::KneeLeft, JointId::ElbowLeft, JointId::HandLeft)
        } else {
            (JointId::KneeRight, JointId::ElbowRight, JointId::HandRight)
        };
        let miss = ray_miss(j(&p, elbow), j(&p, hand), j(&p, knee));
        assert!(
            miss < 0.03,
            "show leg: the arm points {miss} m off the knee"
        );

        // standing up and sitting down
        let (_, p) = perform(Gesture::StandUp, true, None);
        assert!(j(&p, JointId::HipCenter).z > 0.5);
        let (_, p) = perform(Gesture::SitDown, false, None);
        assert!(j(&p, JointId::HipCenter).z < 0.45);

        let (_, p) = perform(Gesture::Distracted, seated, None);
        let look = p.head_pose().transform_vector3(Vec3::X);
        let facing = p.posed().pelvis * Vec3::X;
        assert!(
            look.dot(facing) < 45f32.to_radians().cos(),
            "distracted looks away"
        );
    }
}

/// How far `target` lies from the ray from `a` through `b` (infinite if behind `a`).
fn ray_miss(a: Vec3, b: Vec3, target: Vec3) -> f32 {
    let d = (b - a).normalize();
    let t = (target - a).dot(d);
    if t < 0.0 {
        return f32::INFINITY;
    }
    (target - (a + d * t)).length()
}

#[test]
fn pointing_aims_the_arm_at_the_object_and_looking_turns_the_head() {
    let s = Scene::embedded();
    for seated in [true, false] {
        for (i, o) in s.objects.iter().enumerate() {
            let (_, p) = perform(Gesture::Pointing, seated, Some(i as u32));
            assert_eq!(p.attending(), Some(i));
            let (e, h) = if o.position.y >= 0.0 {
                (JointId::ElbowRight, JointId::HandRight)
            } else {
                (JointId::ElbowLeft, JointId::HandLeft)
            };
            // the child faces -x: the object's +y is their right
            let miss = ray_miss(j(&p, e), j(&p, h), o.position);
            assert!(miss < 0.03, "object {i}: the arm ray misses by {miss} m");
            let s_ = if h == JointId::HandRight {
                JointId::ShoulderRight
            } else {
                JointId::ShoulderLeft
            };
            assert!(ray_miss(j(&p, s_), j(&p, h), o.position) < 0.03);

            let (_, p) = perform(Gesture::Looking, seated, Some(i as u32));
            let head = p.head_pose();
            let gaze = head.transform_vector3(Vec3::X);
            let to = (o.position - Vec3::from(head.translation)).normalize();
            let angle = gaze.dot(to).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(angle < 3.0, "object {i}: the head is {angle} degrees off");
            assert_eq!(p.attending(), Some(i));
        }
    }
}

#[test]
fn clapping_brings_the_hands_together_again_and_again() {
    let (_, mut p) = perform(Gesture::Clapping, true, None);
    let t0 = p.gesture_started_s() + 1.0;
    let (mut lo, mut hi, mut closings) = (f32::INFINITY, 0f32, 0);
    let mut was_close = false;
    for k in 0..100 {
        p.update(t0 + k as f64 * 0.01 * 1.5, None);
        let d = (j(&p, JointId::HandLeft) - j(&p, JointId::HandRight)).length();
        lo = lo.min(d);
        hi = hi.max(d);
        let close = d < 0.06;
        if close && !was_close {
            closings += 1;
        }
        was_close = close;
    }
    assert!(
        lo < 0.05 && hi > 0.14,
        "hands between {lo} and {hi} m apart"
    );
    assert!(closings >= 2, "{closings} claps in 1.5 s");
}

#[test]
fn asked_for_the_gesture_being_made_a_child_answers_at_once_and_holds_it() {
    let (_, mut p) = perform(Gesture::HideFace, true, None);
    let mut t = p.gesture_started_s();
    while p.gesture() == Gesture::HideFace && t < 20.0 {
        t += 0.1;
        p.update(t, None);
    }
    assert_eq!(p.gesture(), Gesture::ShowFace, "the face revealed");
    // "show your face" as it is shown: answered in that update, right, and held again
    let r = request(2, Game::PeekABoo, Gesture::ShowFace, None, Asker::Robot);
    t += 0.1;
    p.update(t, Some(&r));
    let a = p.answer().expect("answered at once");
    assert!(a.correct && a.gesture == Gesture::ShowFace && a.request == 2);
    assert!((a.onset_s - t).abs() < 1e-9);
    p.update(t + 0.9, Some(&r));
    assert_eq!(p.gesture(), Gesture::ShowFace, "held after the answer");
}

#[test]
fn hiding_the_face_is_followed_by_showing_it() {
    let (_, mut p) = perform(Gesture::HideFace, true, None);
    let mut t = p.gesture_started_s();
    while p.gesture() == Gesture::HideFace && t < 20.0 {
        t += 0.1;
        p.update(t, None);
    }
    assert_eq!(p.gesture(), Gesture::ShowFace);
    p.update(t + 1.2, None);
    let face = p.head_pose().transform_point3(face_front(p.proportions()));
    for h in [JointId::HandLeft, JointId::HandRight] {
        assert!((j(&p, h) - face).length() > 0.1, "the face is shown again");
    }
}

#[test]
fn idle_fidgets_a_little() {
    let (_, mut p) = child("normal", true);
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for k in 0..200 {
        p.update(k as f64 * 0.05, None);
        if p.gesture() != Gesture::Idle {
            continue;
        }
        let h = j(&p, JointId::Head);
        lo = lo.min(h);
        hi = hi.max(h);
    }
    let span = (hi - lo).length();
    assert!(span > 0.005 && span < 0.15, "the head sways over {span} m");
}

/// Runs `n` requests of a game under a profile and asker, each asked when the child is at their
/// place and attending; returns (successes, mean response time of the successes).
fn trials(profile: Profile, game: Game, asker: Asker, n: u32, seed: u64) -> (u32, f64) {
    let s = scene_with(&format!(
        "role = \"child\"\nprofile = \"{}\"\nposition = [1.8, 0.0]\n",
        match profile {
            Profile::Teacher => "teacher",
            Profile::Normal => "normal",
            Profile::Adhd => "adhd",
        }
    ));
    let mut p = Person::new(&s.people[0], &s, seed);
    let gesture = match game {
        Game::PeekABoo => Gesture::HideFace,
        Game::StandUpSitDown => Gesture::StandUp,
        Game::JustImitate => Gesture::ArmsUp,
        Game::LearnOurBody => Gesture::ShowHead,
    };
    let mut t = 0.0;
    let (mut ok, mut sum) = (0, 0.0);
    for k in 1..=n {
        let mut waited = 0;
        while !p.at_place() {
            t += 0.5;
            p.update(t, None);
            waited += 1;
            assert!(waited < 400, "the child never came back");
        }
        let r = request(k, game, gesture, None, asker);
        let asked = t;
        p.update(t, Some(&r));
        // coarse steps: the behaviour's events keep their own times
        for _ in 0..16 {
            t += 1.0;
            p.update(t, Some(&r));
        }
        if let Some(a) = p.answer()
            && a.request == k
            && a.correct
        {
            ok += 1;
            sum += a.onset_s - asked;
        }
    }
    (ok, sum / f64::from(ok.max(1)))
}

#[test]
fn success_rates_and_response_times_match_the_thesis_tables() {
    // 1000 trials a cell: a success rate's standard error is at most 0.016; the mean response
    // time's is mean * cv / sqrt(successes). Tolerance: 4 standard errors (a cell fails by
    // chance about once in 16 000; 24 cells), fixed seeds.
    let n = 1000;
    for (pi, profile) in [Profile::Teacher, Profile::Normal, Profile::Adhd]
        .into_iter()
        .enumerate()
    {
        for asker in [Asker::Teacher, Asker::Robot] {
            for game in Game::ALL {
                let f = figures(profile, *game, asker);
                let seed = 1000 + pi as u64 * 100 + asker.id() as u64 * 10 + game.id() as u64;
                let (ok, mean) = trials(profile, *game, asker, n, seed);
                let rate = f64::from(ok) / f64::from(n);
                let se = (f.success * (1.0 - f.success) / f64::from(n)).sqrt();
                assert!(
                    (rate - f.success).abs() <= 4.0 * se + 1e-9,
                    "{profile:?} {asker:?} {game:?}: {rate} against {}",
                    f.success
                );
                let se_t = f.mean_response_s * response_cv(profile) / f64::from(ok).sqrt();
                assert!(
                    (mean - f.mean_response_s).abs() <= 4.0 * se_t,
                    "{profile:?} {asker:?} {game:?}: {mean} s against {} s",
                    f.mean_response_s
                );
            }
        }
    }
}

#[test]
fn adhd_attention_drifts_more_often_and_the_teacher_never() {
    let mut share = [0.0; 3];
    for (i, prof) in ["teacher", "normal", "adhd"].iter().enumerate() {
        let (_, mut p) = child(prof, true);
        let mut away = 0;
        let steps = 12_000; // 20 minutes at 10 Hz
        for k in 0..steps {
            p.update(k as f64 * 0.1, None);
            if p.gesture() == Gesture::Distracted {
                away += 1;
            }
        }
        share[i] = f64::from(away) / f64::from(steps);
    }
    assert_eq!(share[0], 0.0);
    assert!(share[1] > 0.02 && share[2] > 2.0 * share[1], "{share:?}");
}

#[test]
fn the_same_seed_gives_the_same_joints_bit_for_bit() {
    let run = |seed: u64| {
        let s = Scene::embedded();
        let mut p = Person::new(&s.people[0], &s, seed);
        let mut trace = Vec::new();
        for k in 0..600 {
            let n = (k / 100) as u32;
            let r = request(n, Game::LearnOurBody, Gesture::ShowLeg, None, Asker::Robot);
            p.update(k as f64 * 0.05, Some(&r));
            trace.push(*p.joints_world());
        }
        trace
    };
    let a = run(5);
    assert!(a == run(5), "same seed, same joints");
    assert!(a != run(6), "another seed, another child");
}

#[test]
fn the_update_rate_does_not_change_the_behaviour() {
    let s = Scene::embedded();
    let mut fine = Person::new(&s.people[0], &s, 9);
    let mut coarse = Person::new(&s.people[0], &s, 9);
    let r = request(1, Game::PeekABoo, Gesture::HideFace, None, Asker::Robot);
    fine.update(1.0, Some(&r));
    coarse.update(1.0, Some(&r));
    for k in 0..300 {
        fine.update(1.0 + k as f64 / 30.0, Some(&r));
    }
    coarse.update(11.0, Some(&r));
    fine.update(11.0, Some(&r));
    assert_eq!(fine.answer(), coarse.answer());
    assert_eq!(fine.gesture(), coarse.gesture());
    assert_eq!(fine.gesture_started_s(), coarse.gesture_started_s());
}

#[test]
fn a_teacher_demonstrates_only_the_teachers_requests() {
    let s = Scene::from_toml(
        "t",
        "[[people]]\nrole = \"child\"\nposition = [1.8, 0]\n\
         [[people]]\nrole = \"teacher\"\nposition = [1.3, -0.85]\n",
    )
    .unwrap();
    let mut t = Person::new(&s.people[1], &s, 3);
    t.update(
        1.0,
        Some(&request(
            1,
            Game::JustImitate,
            Gesture::Salute,
            None,
            Asker::Robot,
        )),
    );
    t.update(8.0, None);
    assert_eq!(t.answer(), None);
    let r = request(2, Game::JustImitate, Gesture::Salute, None, Asker::Teacher);
    t.update(9.0, Some(&r));
    t.update(15.0, Some(&r));
    let a = t.answer().unwrap();
    assert!(a.correct && a.gesture == Gesture::Salute && a.request == 2);
    // an adult: taller than the child
    assert!(head_top(&t).z > 1.5);
}

#[test]
fn a_spoken_answer_says_the_word_from_the_mouth() {
    let (_, mut p) = child("teacher", true);
    let mut r = request(
        1,
        Game::JustImitate,
        Gesture::Looking,
        Some(1),
        Asker::Robot,
    );
    r.word = bica_shm_types::task::Word::Blue.id();
    let mut t = 0.0;
    p.update(t, Some(&r));
    while p.answer().is_none() && t < 10.0 {
        t += 0.05;
        p.update(t, Some(&r));
    }
    let a = p.answer().unwrap();
    p.update(a.onset_s + 0.2, Some(&r));
    let said = p.saying().expect("saying the word");
    assert_eq!(said.word, bica_shm_types::task::Word::Blue);
    let head = Vec3::from(p.head_pose().translation);
    assert!((said.mouth - head).length() < 0.12);
    p.update(a.onset_s + 3.0, Some(&r));
    assert_eq!(p.saying(), None);
}

// ---- the tracker -----------------------------------------------------------------------------

/// The default robot's camera: on its head, tilted down 8 degrees (world from skeleton space).
fn camera(s: &Scene) -> Affine3A {
    let tilt = s.robot.kinect_tilt_deg.to_radians();
    let fwd = Vec3::new(tilt.cos(), 0.0, tilt.sin());
    let up = Vec3::new(-tilt.sin(), 0.0, tilt.cos());
    let left = Vec3::Y;
    Affine3A::from_mat3_translation(
        glam::Mat3::from_cols(left, up, fwd),
        Vec3::new(0.03, 0.0, s.robot.floor_z + 0.38),
    )
}

/// A label image with a disc of each joint's own part at its projection.
fn labels_of(p: &Person, cam: &Affine3A, c: &Intrinsics) -> Vec<u32> {
    let mut img = vec![0u32; c.width * c.height];
    let inv = cam.inverse();
    for (k, w) in p.joints_world().iter().enumerate() {
        let id = super::tracker::joint_parts(JointId::ALL[k])[0];
        let Some(px) = c.project(inv.transform_point3(*w)) else {
            continue;
        };
        paint(&mut img, c, px.x, px.y, 4, Person::label(0, id).pack());
    }
    img
}

fn paint(img: &mut [u32], c: &Intrinsics, u: f32, v: f32, r: i64, label: u32) {
    for dv in -r..=r {
        for du in -r..=r {
            let (x, y) = (u as i64 + du, v as i64 + dv);
            if x >= 0 && y >= 0 && (x as usize) < c.width && (y as usize) < c.height {
                img[y as usize * c.width + x as usize] = label;
            }
        }
    }
}

fn frame() -> Box<KinectFrame> {
    bytemuck::zeroed_box()
}

#[test]
fn the_default_view_holds_the_whole_child_sitting_and_standing() {
    for seated in [true, false] {
        let (s, p) = child("normal", seated);
        let cam = camera(&s);
        let inv = cam.inverse();
        for w in p.joints_world() {
            let q = inv.transform_point3(*w);
            let px = RGB.project(q).unwrap();
            assert!(RGB.contains(px), "seated {seated}: {w} at {px}");
            assert!(q.z > 0.8 && q.z < 4.0);
        }
        let top = inv.transform_point3(head_top(&p));
        assert!(RGB.contains(RGB.project(top).unwrap()));
        assert!(p.expected_face_pixels(&cam, &RGB) > 300);
        assert!(p.in_view(&cam, &RGB));
        let t = p.truth(&cam, &RGB, true);
        assert_eq!((t.role, t.in_view, t.face_visible), (0, 1, 1));
        assert_eq!(t.gesture, Gesture::Idle.id());
        let c = Vec3::from(t.joints_camera[JointId::Head as usize]);
        // 1.5-1.95 m along the camera's axis, on its centre line (the child is 1.77 m away, standing
        // up a step nearer and higher)
        assert!((1.5..1.95).contains(&c.z) && c.x.abs() < 0.1, "{c}");
    }
}

#[test]
fn the_tracker_reports_joints_tracked_inferred_and_lost() {
    let (s, p) = child("normal", true);
    let cam = camera(&s);
    let mut labels = labels_of(&p, &cam, &RGB);
    let mut tr = Tracker::new(1);
    let mut out = frame();
    let people = [p];
    tr.observe(0, &people, &cam, &RGB, &labels, &mut out);
    assert_eq!(out.skeleton_count, 1);
    let sk = out.skeletons[0];
    assert!(sk.tracking_id != 0 && sk.state == tracking::TRACKED);
    assert!(sk.joints.iter().all(|j| j.state == tracking::TRACKED));
    let id = sk.tracking_id;
    // the table in front of the knees: those joints become inferred
    let inv = cam.inverse();
    for k in [JointId::KneeLeft, JointId::KneeRight] {
        let px = RGB.project(inv.transform_point3(j(&people[0], k))).unwrap();
        paint(
            &mut labels,
            &RGB,
            px.x,
            px.y,
            6,
            crate::geometry::Label::Table.pack(),
        );
    }
    tr.observe(1, &people, &cam, &RGB, &labels, &mut out);
    assert_eq!(out.skeleton_count, 1);
    assert_eq!(
        out.skeletons[0].tracking_id, id,
        "the same id while in view"
    );
    for (k, jt) in out.skeletons[0].joints.iter().enumerate() {
        let hidden = matches!(JointId::ALL[k], JointId::KneeLeft | JointId::KneeRight);
        let want = if hidden {
            tracking::INFERRED
        } else {
            tracking::TRACKED
        };
        assert_eq!(jt.state, want, "{:?}", JointId::ALL[k]);
    }
    // everything covered: lost
    let blank = vec![crate::geometry::Label::Room.pack(); RGB.width * RGB.height];
    tr.observe(2, &people, &cam, &RGB, &blank, &mut out);
    assert_eq!(out.skeleton_count, 0);
    // back in view: a new id
    tr.observe(
        3,
        &people,
        &cam,
        &RGB,
        &labels_of(&people[0], &cam, &RGB),
        &mut out,
    );
    assert_eq!(out.skeleton_count, 1);
    assert_ne!(out.skeletons[0].tracking_id, id);
    // a person outside the image is not tracked at all
    let away = scene_with("role = \"child\"\nposition = [1.8, 2.3]\nfacing_deg = 180\n");
    let q = Person::new(&away.people[0], &away, 1);
    let labels = labels_of(&q, &cam, &RGB);
    tr.observe(4, &[q], &cam, &RGB, &labels, &mut out);
    assert_eq!(out.skeleton_count, 0);
}

#[test]
fn the_trackers_jitter_is_small_bounded_and_seeded() {
    let (s, p) = child("normal", true);
    let cam = camera(&s);
    let mut labels = labels_of(&p, &cam, &RGB);
    let inv = cam.inverse();
    let px = RGB
        .project(inv.transform_point3(j(&p, JointId::HandLeft)))
        .unwrap();
    paint(
        &mut labels,
        &RGB,
        px.x,
        px.y,
        6,
        crate::geometry::Label::Object(0).pack(),
    );
    let people = [p];
    let mut tr = Tracker::new(4);
    let mut out = frame();
    let mut sum2 = [0.0f64; 2];
    let mut n = [0u32; 2];
    for f in 0..300 {
        tr.observe(f, &people, &cam, &RGB, &labels, &mut out);
        for (k, jt) in out.skeletons[0].joints.iter().enumerate() {
            let truth = inv.transform_point3(people[0].joints_world()[k]);
            let d = Vec3::from(jt.position) - truth;
            let inferred = jt.state == tracking::INFERRED;
            let sigma = super::tracker::jitter_sigma_m(truth.z, inferred);
            assert!(d.abs().max_element() <= 3.0 * sigma + 1e-6, "{d}");
            sum2[inferred as usize] += f64::from(d.length_squared()) / 3.0;
            n[inferred as usize] += 1;
        }
    }
    let rms = |i: usize| (sum2[i] / f64::from(n[i])).sqrt();
    assert!(n[1] == 300, "the covered hand is inferred");
    assert!((0.003..0.008).contains(&rms(0)), "tracked rms {}", rms(0));
    assert!(rms(1) > 3.0 * rms(0), "inferred joints jitter more");
    // the jitter is the frame's and the seed's
    let mut a = frame();
    let mut b = frame();
    Tracker::new(4).observe(17, &people, &cam, &RGB, &labels, &mut a);
    tr.observe(17, &people, &cam, &RGB, &labels, &mut b);
    assert_eq!(a.skeletons[0].joints, b.skeletons[0].joints);
    Tracker::new(5).observe(17, &people, &cam, &RGB, &labels, &mut b);
    assert_ne!(a.skeletons[0].joints, b.skeletons[0].joints);
}

#[test]
fn a_face_is_visible_unless_hidden_or_turned_away() {
    let (s, p) = child("normal", true);
    let cam = camera(&s);
    let expected = p.expected_face_pixels(&cam, &RGB);
    assert!(
        expected > 100,
        "a face at the table fills pixels: {expected}"
    );
    let e = u64::from(expected);
    assert!(face_visible(e * 9 / 10, expected));
    assert!(
        face_visible(e.div_ceil(2), expected),
        "half of it is enough"
    );
    assert!(!face_visible(e.div_ceil(2) - 1, expected), "less than half");
    assert!(!face_visible(e * 3 / 10, expected), "hands over most of it");
    assert!(!face_visible(0, expected), "out of sight");
    // turned from the camera: half-turned still shows a face; beyond 60 degrees or with the
    // back to it, none is expected
    let turned = |deg: f32| {
        let s = scene_with(&format!(
            "role = \"child\"\nposition = [1.8, 0.0]\nseated = true\nfacing_deg = {deg}\n"
        ));
        Person::new(&s.people[0], &s, 1).expected_face_pixels(&cam, &RGB)
    };
    assert!(turned(180.0 - 40.0) > expected / 2, "40 degrees off");
    assert_eq!(turned(180.0 - 70.0), 0, "70 degrees off");
    assert_eq!(turned(180.0 + 70.0), 0, "70 degrees off the other way");
    assert_eq!(turned(0.0), 0, "the back to the camera");
}

#[test]
fn a_distracted_child_sometimes_walks_out_of_view_and_comes_back() {
    let (s, mut p) = child("adhd", true);
    let cam = camera(&s);
    let inv = cam.inverse();
    let (mut left_view, mut came_back) = (false, false);
    for k in 0..36_000 {
        p.update(k as f64 * 0.1, None);
        let hip = inv.transform_point3(j(&p, JointId::HipCenter));
        let inside = RGB.project(hip).is_some_and(|px| RGB.contains(px));
        if !inside {
            assert!(p.walking_off() && p.gesture() == Gesture::Distracted);
            left_view = true;
        } else if left_view && p.at_place() {
            came_back = true;
            break;
        }
    }
    assert!(left_view && came_back, "left {left_view}, back {came_back}");
    let cam_truth = p.truth(&cam, &RGB, false);
    assert_eq!(cam_truth.in_view, 1);
    // back on the chair
    p.update(p.gesture_started_s() + 2.0, None);
    if p.gesture() == Gesture::Idle {
        assert!(j(&p, JointId::HipCenter).z < 0.45);
    }
}

/// A rough look through the default camera (points splatted on every solid's surface, a depth
/// buffer, Lambert shading): `BICA_VIEW_DIR=dir cargo test -p bica-world look_through -- --ignored`
/// writes `seated.ppm` and `arms_up.ppm` there. Not the renderer: a sanity check of the scene.
#[test]
#[ignore]
fn look_through_the_default_camera() {
    use crate::geometry::{Primitive, Shape};
    let Ok(dir) = std::env::var("BICA_VIEW_DIR") else {
        return;
    };
    let surface = |s: &Shape, u: f32, v: f32| -> (Vec3, Vec3) {
        let (th, ph) = (u * std::f32::consts::TAU, (v - 0.5) * std::f32::consts::PI);
        let sph = Vec3::new(ph.cos() * th.cos(), ph.cos() * th.sin(), ph.sin());
        match *s {
            Shape::Sphere { radius } => (sph * radius, sph),
            Shape::Ellipsoid { radii } => (sph * radii, (sph / radii).normalize()),
            Shape::Capsule {
                radius,
                half_height,
            } => {
                let z = if sph.z >= 0.0 {
                    half_height
                } else {
                    -half_height
                };
                let band = (v - 0.5).abs() < 0.25;
                if band {
                    let n = Vec3::new(th.cos(), th.sin(), 0.0);
                    (n * radius + Vec3::Z * ((v - 0.5) * 4.0 * half_height), n)
                } else {
                    (sph * radius + Vec3::Z * z, sph)
                }
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                let n = Vec3::new(th.cos(), th.sin(), 0.0);
                if v > 0.9 {
                    (
                        Vec3::new(n.x * radius * u, n.y * radius * u, half_height),
                        Vec3::Z,
                    )
                } else {
                    (
                        n * radius + Vec3::Z * ((v / 0.9 - 0.5) * 2.0 * half_height),
                        n,
                    )
                }
            }
            Shape::Cuboid { half } | Shape::Prism { half } => {
                let face = (u * 6.0) as usize % 6;
                let (a, b) = ((u * 6.0).fract() * 2.0 - 1.0, v * 2.0 - 1.0);
                let (p, n) = match face {
                    0 => (Vec3::new(1.0, a, b), Vec3::X),
                    1 => (Vec3::new(-1.0, a, b), -Vec3::X),
                    2 => (Vec3::new(a, 1.0, b), Vec3::Y),
                    3 => (Vec3::new(a, -1.0, b), -Vec3::Y),
                    4 => (Vec3::new(a, b, 1.0), Vec3::Z),
                    _ => (Vec3::new(a, b, -1.0), -Vec3::Z),
                };
                (p * half, n)
            }
        }
    };
    let shot = |name: &str, gesture: Option<Gesture>| {
        let s = Scene::embedded();
        let mut p = Person::new(&s.people[0], &s, 3);
        if let Some(g) = gesture {
            let r = request(1, Game::JustImitate, g, Some(0), Asker::Robot);
            let mut t = 0.0;
            while p.answer().is_none() && t < 30.0 {
                t += 0.05;
                p.update(t, Some(&r));
            }
            p.update(t + 1.5, Some(&r));
        }
        let mut prims: Vec<Primitive> = Vec::new();
        s.static_primitives(&mut prims);
        p.primitives(0, &mut prims);
        let cam = camera(&s);
        let inv = cam.inverse();
        let (w, h) = (RGB.width, RGB.height);
        let mut z = vec![f32::INFINITY; w * h];
        let mut img = vec![[40u8, 40, 60]; w * h];
        let light = s.lighting.direction;
        for pr in &prims {
            let n = 400;
            for i in 0..n {
                for k in 0..n {
                    let (lp, ln) = surface(&pr.shape, i as f32 / n as f32, k as f32 / n as f32);
                    let wp = pr.pose.transform_point3(lp);
                    let wn = pr.pose.transform_vector3(ln).normalize();
                    let q = inv.transform_point3(wp);
                    let Some(px) = RGB.project(q) else { continue };
                    if !RGB.contains(px) {
                        continue;
                    }
                    let idx = px.y as usize * w + px.x as usize;
                    if q.z < z[idx] {
                        z[idx] = q.z;
                        let shade =
                            s.lighting.ambient + s.lighting.intensity * wn.dot(light).max(0.0);
                        let c = (pr.colour * shade).clamp(Vec3::ZERO, Vec3::ONE);
                        let g = |x: f32| (x.powf(1.0 / 2.2) * 255.0) as u8;
                        img[idx] = [g(c.x), g(c.y), g(c.z)];
                    }
                }
            }
        }
        let mut out = format!("P6 {w} {h} 255\n").into_bytes();
        for px in &img {
            out.extend_from_slice(px);
        }
        std::fs::write(format!("{dir}/{name}.ppm"), out).unwrap();
    };
    shot("seated", None);
    shot("arms_up", Some(Gesture::ArmsUp));
    shot("pointing", Some(Gesture::Pointing));
    shot("hide_face", Some(Gesture::HideFace));
    shot("stand_up", Some(Gesture::StandUp));
    shot("show_leg", Some(Gesture::ShowLeg));
}

#[test]
fn a_scripted_child_answers_as_the_script_says_and_repeats_its_last_entry() {
    let s = scene_with(
        "role = \"child\"\nprofile = \"adhd\"\nposition = [1.8, 0.0]\n\
         answers = [\"right\", \"right\", \"wrong\", \"none\", \"wrong\"]\n",
    );
    let mut p = Person::new(&s.people[0], &s, 3);
    let asked = Gesture::ShowHead;
    let mut t = 0.0;
    // right, right, wrong, none, wrong, then wrong again (the last entry repeats)
    let want = [
        Some(true),
        Some(true),
        Some(false),
        None,
        Some(false),
        Some(false),
    ];
    for (k, want) in (1..).zip(want) {
        let mut waited = 0;
        while !p.at_place() {
            t += 0.5;
            p.update(t, None);
            waited += 1;
            assert!(waited < 400, "the child never came back");
        }
        let r = request(k, Game::LearnOurBody, asked, None, Asker::Robot);
        p.update(t, Some(&r));
        for _ in 0..16 {
            t += 1.0;
            p.update(t, Some(&r));
        }
        let got = p.answer().filter(|a| a.request == k);
        assert_eq!(got.map(|a| a.correct), want, "request {k}: {got:?}");
        if let Some(a) = got {
            assert_eq!(a.gesture == asked, a.correct, "request {k}: {a:?}");
            assert!(Game::LearnOurBody.gestures().contains(&a.gesture));
        }
    }
}
