//! The world put together, in process on simulated time: what the Kinect's frames show is what
//! the world holds true, and the same seed gives the same frames.

use bica_hw::camera;
use bica_hw::dynamixel::virtual_servo::STANDING;
use bica_shm_types::kinect::{JointId, KinectFrame, tracking};
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{TaskRequest, WorldTruth};
use bica_world::geometry::{BodyPart, Label};
use bica_world::scene::{Scene, StartPose};
use bica_world::world::World;
use bytemuck::bytes_of;

struct Run {
    world: World,
    frame: Box<KinectFrame>,
    truth: Box<WorldTruth>,
}

impl Run {
    fn new(scene: Scene) -> Self {
        Self {
            world: World::new(scene).expect("the world"),
            frame: bytemuck::zeroed_box(),
            truth: bytemuck::zeroed_box(),
        }
    }

    fn frames(&mut self, n: usize, request: Option<&TaskRequest>) {
        for _ in 0..n {
            self.world
                .next_frame(request, &mut self.frame, &mut self.truth);
        }
    }

    /// Frames until `pred` holds (at most `n`); whether it did.
    fn until(
        &mut self,
        n: usize,
        request: Option<&TaskRequest>,
        pred: impl Fn(&Run) -> bool,
    ) -> bool {
        for _ in 0..n {
            self.frames(1, request);
            if pred(self) {
                return true;
            }
        }
        false
    }

    fn labels(&self) -> &[u32] {
        self.world.camera().renderer().labels()
    }
}

/// A child who always does what is asked (the teacher's profile), seated at the table.
fn obedient_child() -> Scene {
    Scene::from_toml(
        "test",
        r#"
[[people]]
role = "child"
profile = "teacher"
position = [1.80, 0.0]
seated = true
condition = "robot"
height_m = 1.10
"#,
    )
    .expect("a valid scene")
}

fn request(n: u32, gesture: Gesture) -> TaskRequest {
    let mut r = TaskRequest::none();
    r.request = n;
    r.game = Game::PeekABoo.id();
    r.gesture = gesture.id();
    r.asker = Asker::Robot.id();
    r.timeout_ms = 10_000;
    r
}

#[test]
fn the_same_seed_gives_the_same_frames_bit_for_bit() {
    let ask = request(1, Gesture::ArmsUp);
    let mut a = Run::new(Scene::embedded().with_seed(7));
    let mut b = Run::new(Scene::embedded().with_seed(7));
    let mut c = Run::new(Scene::embedded().with_seed(8));
    for k in 0..40 {
        let r = (k >= 5).then_some(&ask);
        a.frames(1, r);
        b.frames(1, r);
        c.frames(1, r);
        assert!(
            bytes_of(&*a.frame) == bytes_of(&*b.frame),
            "frame {k} differs between two worlds of one seed"
        );
        assert!(
            bytes_of(&*a.truth) == bytes_of(&*b.truth),
            "truth {k} differs"
        );
    }
    assert!(
        a.frame.rgb[..] != c.frame.rgb[..],
        "another seed, the same image"
    );
    assert!(
        a.frame.audio.samples != c.frame.audio.samples,
        "another seed, the same sound"
    );
}

#[test]
fn tracked_joints_lie_on_the_childs_pixels_and_blocks_at_their_projected_pixels() {
    let mut run = Run::new(Scene::embedded());
    run.frames(45, None);
    assert_eq!(run.frame.skeleton_count, 1, "the seated child is tracked");
    let (w, h) = (camera::RGB.width, camera::RGB.height);
    let child = |v: u32| matches!(Label::unpack(v), Label::Person(0, _));
    let skeleton = run.frame.skeletons[0];
    let mut tracked = 0;
    for (j, joint) in skeleton.joints.iter().enumerate() {
        if joint.state != tracking::TRACKED {
            continue;
        }
        tracked += 1;
        let px = camera::RGB
            .project(glam::Vec3::from_array(joint.position))
            .expect("a tracked joint in front of the camera");
        // within 3 pixels (the tracker's jitter is a few mm, about a pixel at 1.8 m)
        let near = (-3i32..=3).any(|dy| {
            (-3i32..=3).any(|dx| {
                let (x, y) = (px.x as i32 + dx, px.y as i32 + dy);
                (0..w as i32).contains(&x)
                    && (0..h as i32).contains(&y)
                    && child(run.labels()[y as usize * w + x as usize])
            })
        });
        assert!(
            near,
            "tracked joint {j} at {px} is not on the child's pixels"
        );
    }
    assert!(tracked >= 10, "only {tracked} joints tracked");

    // each block: its truth's pixel shows that block, at its depth within the quantisation
    for (i, o) in run.truth.objects[..run.truth.object_count as usize]
        .iter()
        .enumerate()
    {
        let (x, y) = (o.pixel[0].round() as usize, o.pixel[1].round() as usize);
        assert!(
            x < w && y < h,
            "block {i} projects outside the image: {:?}",
            o.pixel
        );
        assert_eq!(
            Label::unpack(run.labels()[y * w + x]),
            Label::Object(i as u8),
            "block {i}'s projected pixel shows something else"
        );
        let z = camera::raw_to_metres(run.frame.depth[y * w + x]).expect("a depth reading");
        // the centre lies inside the block: the surface seen is nearer by at most its size
        let near_face = o.camera[2] - o.size.iter().cloned().fold(0.0, f32::max);
        assert!(
            z >= near_face - camera::quantisation_m(z)
                && z <= o.camera[2] + camera::quantisation_m(z),
            "block {i}: depth {z} m against its centre at {} m",
            o.camera[2]
        );
    }
}

#[test]
fn a_hidden_face_and_a_child_out_of_view_are_what_the_frames_show() {
    let mut run = Run::new(obedient_child());
    run.frames(30, None);
    let face_pixels = |r: &Run| {
        let face = Label::Person(0, BodyPart::Face as u16).pack();
        r.labels().iter().filter(|&&l| l == face).count()
    };
    let shown = face_pixels(&run);
    assert!(
        shown > 50,
        "the face is hardly visible at start: {shown} pixels"
    );
    assert_eq!(run.truth.people[0].face_visible, 1);

    let hide = request(1, Gesture::HideFace);
    assert!(
        run.until(300, Some(&hide), |r| r.truth.people[0].face_visible == 0),
        "the child never hid the face"
    );
    assert!(
        face_pixels(&run) * 2 < shown,
        "a hidden face still shows {} of {shown} pixels (more than half)",
        face_pixels(&run)
    );
    let hands =
        |r: &Run, j: JointId| glam::Vec3::from_array(r.truth.people[0].joints_camera[j as usize]);
    let head = hands(&run, JointId::Head);
    assert!(
        hands(&run, JointId::HandLeft).z < head.z && hands(&run, JointId::HandRight).z < head.z,
        "the hands are not between the face and the camera"
    );
    let show = request(2, Gesture::ShowFace);
    assert!(
        run.until(300, Some(&show), |r| r.truth.people[0].face_visible == 1),
        "the child never showed the face again"
    );

    // a child standing far off to the side: not in the image, not tracked
    let mut away = Run::new(
        Scene::from_toml(
            "test",
            r#"
[[people]]
role = "child"
profile = "teacher"
position = [1.80, 2.2]
seated = false
condition = "robot"
height_m = 1.10
"#,
        )
        .expect("a valid scene"),
    );
    away.frames(30, None);
    assert_eq!(away.truth.people[0].in_view, 0);
    assert_eq!(
        away.frame.skeleton_count, 0,
        "a child out of view is tracked"
    );
    assert!(
        !away
            .labels()
            .iter()
            .any(|&l| matches!(Label::unpack(l), Label::Person(0, _))),
        "a child out of view is in the image"
    );
}

#[test]
fn the_view_moves_when_the_robot_leans() {
    let mut run = Run::new(Scene::embedded());
    run.frames(30, None);
    let axis = |r: &Run| {
        glam::Vec3::new(
            r.truth.camera_pose[6],
            r.truth.camera_pose[7],
            r.truth.camera_pose[8],
        )
    };
    let before = axis(&run);
    // bend both hips by 15 degrees (51 units), mirrored as the file's poses are
    let mut lean = STANDING;
    lean[10] -= 51;
    lean[11] += 51;
    run.world.physics().hold(&lean);
    run.frames(45, None);
    let turned = before.angle_between(axis(&run)).to_degrees();
    assert!(turned > 5.0, "the head turned by only {turned:.1} degrees");
    assert_eq!(
        run.truth.robot_fallen, 0,
        "leaning 15 degrees toppled the robot"
    );
    // the accelerometer follows the head: gravity seen along the camera's axes
    let g = glam::Vec3::from_array(run.frame.accel);
    assert!((g.length() - 9.81).abs() < 1.0, "{g}");
}

/// The camera's heading (its forward axis about z, degrees), the torso's and the feet's places.
fn stance(world: &mut World) -> (f32, [glam::Vec3; 3]) {
    let physics = world.physics();
    let view = physics.view();
    let ahead = glam::Vec3::from(view.camera.matrix3.z_axis);
    let body = physics.body();
    let desc = body.description();
    let foot = |name: &str| {
        let link = desc.link(name).expect("a foot");
        glam::Vec3::from(body.link_pose(link).translation)
    };
    let places = [view.status.torso_position, foot("r_foot"), foot("l_foot")];
    (ahead.y.atan2(ahead.x).to_degrees(), places)
}

#[test]
fn the_held_robot_neither_turns_nor_slides_in_a_minute_standing_or_sitting() {
    // a servo-held robot on a floor of friction 0.8 stands still: it used to turn on its feet
    // by 0.75 degree a second (standing; sitting the other way), its feet sliding centimetres
    for pose in [StartPose::Standing, StartPose::Sitting] {
        let mut scene = Scene::embedded();
        scene.robot.start_pose = pose;
        let mut world = World::new(scene).expect("the world");
        let steps = |world: &mut World, seconds: f32| {
            let n = (seconds / world.physics().dt_s()).round() as usize;
            for _ in 0..n {
                world.physics().step();
            }
        };
        // settled on its feet first
        steps(&mut world, 1.0);
        let (yaw0, places0) = stance(&mut world);
        let (mut turn, mut slide) = (0.0f32, 0.0f32);
        for _ in 0..120 {
            steps(&mut world, 0.5);
            let (yaw, places) = stance(&mut world);
            turn = turn.max((yaw - yaw0).abs());
            for (p, p0) in places.iter().zip(&places0) {
                slide = slide.max((*p - *p0).truncate().length());
            }
        }
        let status = world.physics().view().status;
        eprintln!("{pose:?}: turned {turn} degrees, slid {} mm", slide * 1e3);
        assert!(!status.fallen, "{pose:?}: {status:?}");
        assert!(turn < 1.0, "{pose:?}: turned {turn} degrees in 60 s");
        assert!(slide < 0.005, "{pose:?}: slid {} mm in 60 s", slide * 1e3);
    }
}
