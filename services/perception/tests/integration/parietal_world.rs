//! The parietal lobe on the simulated world: the child, asked to point at a block, is seen
//! pointing at that block.

use bica_perception::gestures::model::PeopleModels;
use bica_perception::pipeline::Pipeline;
use bica_perception::temporal::models::Models;
use bica_perception::visual_cortex::Object;
use bica_shm_types::task::{Asker, Game, Gesture};
use bica_shm_types::{KinectFrame, TaskRequest, WorldTruth};
use bica_world::scene::Scene;
use bica_world::world::World;
use glam::Vec2;

/// Frames (30 Hz) to wait for the child to answer.
const PATIENCE: usize = 30 * 20;

/// The index among `objects` of the one over block `k`'s projected centre.
fn object_of_block(objects: &[Object], truth: &WorldTruth, k: usize) -> Option<usize> {
    let at = Vec2::from_array(truth.objects[k].pixel);
    objects
        .iter()
        .enumerate()
        .min_by(|a, b| {
            a.1.centroid
                .distance(at)
                .total_cmp(&b.1.centroid.distance(at))
        })
        .filter(|(_, o)| o.centroid.distance(at) < 25.0)
        .map(|(i, _)| i)
}

#[test]
fn the_child_asked_to_point_at_a_block_points_at_it() {
    let mut pipeline = Pipeline::new(
        Models::embedded().unwrap(),
        PeopleModels::embedded().unwrap(),
    );
    let mut pointed_right = 0;
    let mut asked = 0;
    for (seed, block) in [(1u64, 0usize), (2, 2), (3, 1), (4, 3)] {
        let mut world = World::new(Scene::embedded().with_seed(seed)).unwrap();
        let mut frame: Box<KinectFrame> = bytemuck::zeroed_box();
        let mut truth: Box<WorldTruth> = bytemuck::zeroed_box();
        let mut ask = TaskRequest::none();
        ask.request = 1;
        ask.game = Game::JustImitate.id();
        ask.gesture = Gesture::Pointing.id();
        ask.asker = Asker::Robot.id();
        ask.object = block as u32;
        ask.timeout_ms = 20_000;
        // wait until the child points, then a second more for the arm to reach out
        let mut since = None;
        for k in 0..PATIENCE {
            world.next_frame(Some(&ask), &mut frame, &mut truth);
            let child = &truth.people[0];
            if since.is_none() && child.gesture == Gesture::Pointing.id() {
                since = Some(k);
            }
            if since.is_some_and(|s| k >= s + 30) {
                break;
            }
        }
        if since.is_none() || truth.people[0].gesture != Gesture::Pointing.id() {
            // this child did something else (the profile's error rate); not this test's case
            continue;
        }
        asked += 1;
        // the whole pipeline: the first tracked person's arm, the objects it found
        let sight = pipeline.see(&frame).unwrap();
        assert!(sight.table.is_ok(), "seed {seed}: no table");
        let objects: Vec<Object> = sight.objects[..sight.count]
            .iter()
            .flatten()
            .map(|s| s.object)
            .collect();
        let p = sight.pointing.expect("an arm points");
        let want = object_of_block(&objects, &truth, block).expect("the block is seen");
        let got = sight.pointed;
        if got == Some(want) {
            pointed_right += 1;
        } else {
            eprintln!(
                "seed {seed}: pointed at {got:?}, block {block} is object {want}; {p:?}; objects {:?}",
                objects.iter().map(|o| o.on_table).collect::<Vec<_>>()
            );
        }
    }
    assert!(asked >= 3, "the children pointed in {asked} of 4 scenes");
    assert_eq!(pointed_right, asked, "{pointed_right} of {asked} right");
}
