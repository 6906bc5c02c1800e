// temporary experiment: per-phase tick times at 1 kHz under SCHED_FIFO with sleeps
use bica_limbic::amygdala::{Amygdala, AmygdalaParams};
use bica_limbic::basal_ganglia::{BasalGanglia, BasalGangliaParams};
use bica_limbic::hippocampus::{Hippocampus, HippocampusParams};
use bica_limbic::substrate::ModelParams;
use bica_limbic::tissue::{Tissue, TissueParams};
use std::time::{Duration, Instant};

fn main() {
    let ftz = std::env::var("FTZ").is_ok();
    let sleep = std::env::var("NOSLEEP").is_err();
    unsafe {
        let p = libc::sched_param { sched_priority: 80 };
        libc::sched_setscheduler(0, libc::SCHED_FIFO, &p);
        libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE);
    }
    if ftz {
        #[allow(deprecated)]
        unsafe {
            use std::arch::x86_64::*;
            _mm_setcsr(_mm_getcsr() | 0x8040);
        }
    }
    let m = ModelParams::default();
    let mut a = Amygdala::new(AmygdalaParams::default(), &m).unwrap();
    let mut h = Hippocampus::new(HippocampusParams::default(), &m).unwrap();
    let mut b = BasalGanglia::new(BasalGangliaParams::default(), &m).unwrap();
    let mut t = Tissue::new(TissueParams::default()).unwrap();
    let mut hist: Vec<hdrhistogram::Histogram<u64>> = (0..5)
        .map(|_| hdrhistogram::Histogram::new(3).unwrap())
        .collect();
    let n = 20000;
    for k in 0..n {
        if k % 400 == 0 {
            let good = (k / 400) % 3 != 0;
            let (rt, e) = if good { (0.6, 2.0) } else { (5.0, 50.0) };
            let r = a.perceive(rt, e).unwrap();
            let s = a.state();
            h.perceive(good, s.arousal, s.valence);
            let hs = h.state();
            b.perceive(r, hs.performance, hs.episodic_response);
        }
        let t0 = Instant::now();
        a.step(1.0);
        let t1 = Instant::now();
        h.step(1.0);
        let t2 = Instant::now();
        b.step(1.0);
        let t3 = Instant::now();
        std::hint::black_box(t.step([0.5, 0.3, 0.2]));
        let t4 = Instant::now();
        if k > 1000 {
            for (i, d) in [t1 - t0, t2 - t1, t3 - t2, t4 - t3, t4 - t0]
                .iter()
                .enumerate()
            {
                hist[i].record(d.as_nanos() as u64).unwrap();
            }
        }
        if sleep {
            std::thread::sleep(Duration::from_micros(1000).saturating_sub(t4 - t0));
        }
    }
    for (name, hh) in ["amygdala", "hippocampus", "bg", "tissue", "total"]
        .iter()
        .zip(&hist)
    {
        println!(
            "{name:<12} p50 {:>7.1} p90 {:>7.1} p99 {:>7.1} max {:>8.1} us",
            hh.value_at_quantile(0.5) as f64 / 1e3,
            hh.value_at_quantile(0.9) as f64 / 1e3,
            hh.value_at_quantile(0.99) as f64 / 1e3,
            hh.max() as f64 / 1e3
        );
    }
}
