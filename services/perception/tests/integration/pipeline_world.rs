//! The stages together on the simulated world's frames: every visible block recognised by the
//! embedded default models, on scenes they were not trained on, each with its place in the
//! robot's torso frame, and the child's face seen, without allocating once warm.

use bica_alloc_count::allocations;
use bica_perception::gestures::model::PeopleModels;
use bica_perception::pipeline::Pipeline;
use bica_perception::temporal::models::Models;
use bica_shm_types::task::{Colour, Shape};
use bica_shm_types::{KinectFrame, WorldTruth};
use bica_world::scene::Scene;
use bica_world::world::World;
use glam::{Vec2, Vec3};

#[test]
fn the_default_scenes_blocks_are_recognised_without_allocating() {
    let mut pipeline = Pipeline::new(
        Models::embedded().unwrap(),
        PeopleModels::embedded().unwrap(),
    );
    let (mut right, mut blocks) = (0, 0);
    let mount = bica_hw::pointing::KinectMount::embedded();
    // the default scene's own blocks under three seeds' light; the models were trained on
    // `bica perception dataset` scenes (random blocks, seeds 1000-1299)
    for seed in [2u64, 9, 31] {
        let mut world = World::new(Scene::embedded().with_seed(seed)).unwrap();
        let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
        let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
        for _ in 0..20 {
            world.next_frame(None, &mut frame, &mut truth);
        }
        // once to warm up, then counted
        pipeline.see(&frame).unwrap();
        let mut sight = None;
        let n = allocations(|| sight = Some(pipeline.see(&frame)));
        assert_eq!(n, 0, "seed {seed}: a frame allocated {n} times");
        let sight = sight.unwrap().unwrap();
        assert!(sight.table.is_ok());
        // the child sits at rest facing the robot, their face in view
        let person = sight.person.expect("the child is seen");
        assert_eq!(truth.people[0].face_visible, 1);
        assert!(person.face_present, "seed {seed}: {person:?}");
        for b in &truth.objects[..truth.object_count as usize] {
            if b.visible_pixels < 150 {
                continue;
            }
            blocks += 1;
            let at = Vec2::from_array(b.pixel);
            let seen = sight.objects[..sight.count]
                .iter()
                .flatten()
                .min_by(|x, y| {
                    let d = |s: &&bica_perception::pipeline::Seen| s.object.centroid.distance(at);
                    d(x).total_cmp(&d(y))
                })
                .expect("objects seen");
            // its pointing target: the block's centre in the torso frame, to within its
            // half-size (the points seen are its near faces, not its centre)
            let truth_target = mount.to_torso(Vec3::from_array(b.camera), truth.tilt_deg);
            let off = seen.target.distance(truth_target);
            assert!(
                off < 0.04,
                "seed {seed}: target {} for {truth_target}",
                seen.target
            );
            if Some(seen.colour) == Colour::from_id(b.colour)
                && Some(seen.shape) == Shape::from_id(b.shape)
            {
                right += 1;
            } else {
                eprintln!(
                    "seed {seed}: block {b:?} seen as {:?} {:?}",
                    seen.colour, seen.shape
                );
            }
        }
    }
    assert!(blocks >= 9, "{blocks} blocks in view");
    assert_eq!(right, blocks, "{right} of {blocks} blocks recognised");
}
