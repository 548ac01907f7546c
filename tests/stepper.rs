//! The stepping interface (`talus::stepper`): a session steps as the
//! devices' integrators do, in the case's dimension, and a change of the
//! soil made on the host reaches the device. The GPU cases run on the
//! device `Gpu::open` finds (Mesa's software one where there is no GPU).

mod common;

use talus::integrator::Integrator;
use talus::space::{Real, Vector};
use talus::stepper::{Device, InSession, Session, Stepped};

/// The 2D Bui case at 10 mm (200 particles).
fn bui() -> talus::case::Case {
    common::bui2008(&["resolution.dx=0.01"])
}

/// The soil's positions in id order, flattened.
struct Positions;

impl InSession for Positions {
    type Output = Vec<Real>;
    fn call<const D: usize>(self, s: &mut Stepped<D>) -> Vec<Real> {
        let soil = &s.sim().soil;
        let order = soil.by_id();
        order
            .iter()
            .flat_map(|&i| soil.x[i as usize].iter().copied().collect::<Vec<_>>())
            .collect()
    }
}

/// Every particle's velocity set to `v` (along x), on the host.
struct Push(Real);

impl InSession for Push {
    type Output = ();
    fn call<const D: usize>(self, s: &mut Stepped<D>) {
        let mut v = Vector::<D>::zeros();
        v[0] = self.0;
        s.sim_mut().soil.v.iter_mut().for_each(|x| *x = v);
    }
}

fn steps(session: &mut Session, n: usize) {
    for _ in 0..n {
        session.advance(None).expect("the case runs");
    }
}

#[test]
fn a_session_steps_as_the_integrator_does() {
    let case = bui();
    let mut session = Session::new(case.clone(), Device::Cpu).unwrap();
    assert_eq!((session.dimension(), session.device()), (2, "cpu".into()));
    steps(&mut session, 30);
    let mut sim = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&sim);
    for _ in 0..30 {
        integrator.step(&mut sim).unwrap();
    }
    assert_eq!(session.time(), sim.time);
    let by_id = sim.soil.by_id();
    let expected: Vec<Real> = by_id
        .iter()
        .flat_map(|&i| sim.soil.x[i as usize].iter().copied().collect::<Vec<_>>())
        .collect();
    assert_eq!(session.with(Positions), expected, "bit for bit");
}

/// The device's session against the CPU's: the same clock and, over 20
/// steps of a collapse, positions within round-off of the sums' order; a
/// push given on the host reaches the device's next step.
#[test]
fn a_session_on_the_device_steps_as_on_the_cpu_and_takes_host_changes() {
    let on = |device| {
        let mut session = Session::new(bui(), device).unwrap();
        steps(&mut session, 20);
        let before = session.with(Positions);
        session.with(Push(1.0));
        steps(&mut session, 1);
        (session.time(), before, session.with(Positions))
    };
    let (t_cpu, cpu, cpu_pushed) = on(Device::Cpu);
    let (t_gpu, gpu, gpu_pushed) = on(Device::Gpu);
    assert!(
        (t_cpu - t_gpu).abs() < 1e-12 * t_cpu,
        "{t_cpu} against {t_gpu}"
    );
    let close = |a: &[Real], b: &[Real]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
    assert!(close(&cpu, &gpu), "20 steps apart");
    assert!(
        close(&cpu_pushed, &gpu_pushed),
        "the push taken differently"
    );
    // The push moved the soil along x (about 1 m/s over one step).
    let moved = cpu_pushed
        .iter()
        .zip(&cpu)
        .step_by(2)
        .map(|(a, b)| a - b)
        .fold(Real::INFINITY, Real::min);
    assert!(moved > 0.0, "the push did not act: {moved}");
}
