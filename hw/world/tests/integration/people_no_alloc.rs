//! The people's per-frame work never allocates once built: `Person::update`,
//! `Person::primitives` into a reserved buffer, and `Tracker::observe`.

use bica_alloc_count::allocations;
use bica_hw::camera::RGB;
use bica_shm_types::kinect::KinectFrame;
use bica_shm_types::task::{Asker, Game, Gesture, TaskRequest};
use bica_world::people::{Person, Tracker};
use bica_world::scene::Scene;
use glam::{Affine3A, Mat3, Vec3};

#[test]
fn updating_drawing_and_tracking_people_does_not_allocate() {
    let scene = Scene::from_toml(
        "t",
        "[[people]]\nrole = \"child\"\nprofile = \"adhd\"\nposition = [1.8, 0]\n\
         [[people]]\nrole = \"teacher\"\nposition = [1.3, -0.85]\n",
    )
    .unwrap();
    let mut people: Vec<Person> = scene
        .people
        .iter()
        .enumerate()
        .map(|(i, c)| Person::new(c, &scene, 40 + i as u64))
        .collect();
    let mut tracker = Tracker::new(2);
    let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
    let labels = vec![0u32; RGB.width * RGB.height];
    let camera = Affine3A::from_mat3_translation(
        Mat3::from_cols(Vec3::Y, Vec3::Z, Vec3::X),
        Vec3::new(0.03, 0.0, 0.78),
    );
    let mut prims = Vec::with_capacity(64);
    let games = [
        Game::PeekABoo,
        Game::JustImitate,
        Game::LearnOurBody,
        Game::StandUpSitDown,
    ];
    let gestures = [
        Gesture::HideFace,
        Gesture::Clapping,
        Gesture::ShowLeg,
        Gesture::StandUp,
    ];
    let n = allocations(|| {
        // two simulated minutes at 30 frames a second, a request every 8 s
        for k in 0..3600u32 {
            let t = f64::from(k) / 30.0;
            let i = (k / 240) as usize;
            let r = TaskRequest {
                request: k / 240 + 1,
                game: games[i % 4].id(),
                gesture: gestures[i % 4].id(),
                asker: if i.is_multiple_of(2) {
                    Asker::Teacher
                } else {
                    Asker::Robot
                }
                .id(),
                ..TaskRequest::none()
            };
            for p in people.iter_mut() {
                p.update(t, Some(&r));
            }
            prims.clear();
            for (i, p) in people.iter().enumerate() {
                p.primitives(i as u8, &mut prims);
                let _ = p.saying();
            }
            tracker.observe(u64::from(k), &people, &camera, &RGB, &labels, &mut frame);
        }
    });
    assert_eq!(n, 0, "{n} allocations");
    assert_eq!(prims.len(), 2 * 18);
}
