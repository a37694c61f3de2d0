//! The solver thread. It owns the [`Simulation`], steps it flat out or paced to a playback speed,
//! and checks for commands between steps, so a key press takes effect within one step.
//!
//! Results go to the UI through a latest-value [`Outbox`]: the newest snapshot replaces the
//! previous one (nothing queues up when the UI draws slower than the solver publishes), probe
//! samples accumulate until the UI takes them (a few per simulated output interval). Commands
//! come through a bounded channel.
//!
//! A case in space runs in a [`Session<DVec3>`]; its snapshots are taken in the plane the UI
//! asked for ([`Command::View`]), each particle with its depth behind the picture.

use crate::case::Case;
use crate::probes::Probing;
use crate::run::{Observer, Session, Stop};
use crate::snapshot::{Plane, Scene, Seen, Snapshot};
use glam::{DVec2, DVec3};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Name of the solver thread (the panic hook uses it to tell solver panics from UI panics).
pub const THREAD_NAME: &str = "sphlab-solver";

/// Interval between published snapshots while running: faster than the UI's redraw.
const PUBLISH_EVERY: Duration = Duration::from_millis(25);

/// What the UI asks of the solver.
#[derive(Debug)]
pub enum Command {
    /// Set up this case from t = 0 and run it (or wait paused).
    Load {
        case: Box<Case>,
        paused: bool,
    },
    Pause,
    Resume,
    /// One time step (while paused).
    Step,
    /// Simulated seconds per wall-clock second; None: as fast as possible.
    Speed(Option<f64>),
    /// The plane a case in space is seen in, from the next snapshot on (and for the cases
    /// loaded after); a case in the plane has one view and takes no notice.
    View(Plane),
    Quit,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RunState {
    /// No case loaded yet.
    #[default]
    Idle,
    /// Setting up the particles of a new case.
    Loading,
    Running,
    Paused,
    /// The run reached its case's end time (`time.end`); Space runs on beyond it.
    Finished,
    /// The solver stopped on an error (see [`Outbox::error`]).
    Failed,
}

/// Everything the worker has to say since the UI last looked.
#[derive(Debug, Default)]
pub struct Outbox {
    /// The newest state; older ones are dropped unseen.
    pub snapshot: Option<Snapshot>,
    /// A new run started: the UI drops the samples it holds before adding `samples`.
    pub reset: bool,
    /// Probe samples (t, one value per probe) in time order.
    pub samples: Vec<(f64, Vec<f64>)>,
    pub state: RunState,
    /// Solver steps per wall-clock second over the last half second or so.
    pub steps_per_second: f64,
    /// Wall-clock seconds spent stepping per simulated second since the start of the run.
    pub wall_per_sim: f64,
    /// Simulated seconds per wall-clock second over the last half second or so: the playback
    /// speed actually reached.
    pub sim_per_wall: f64,
    /// Sequence number of the last command carried out.
    pub ack: u64,
    /// Why the solver stopped, when state is Failed.
    pub error: Option<String>,
}

/// The UI's end of the worker.
pub struct Worker {
    commands: SyncSender<(u64, Command)>,
    outbox: Arc<Mutex<Outbox>>,
    handle: Option<JoinHandle<()>>,
    next_seq: u64,
}

impl Worker {
    pub fn spawn() -> Self {
        let (tx, rx) = sync_channel(64);
        let outbox = Arc::new(Mutex::new(Outbox::default()));
        let shared = Arc::clone(&outbox);
        let handle = std::thread::Builder::new()
            .name(THREAD_NAME.to_string())
            .spawn(move || Solver::new(rx, shared).run())
            .expect("cannot start the solver thread");
        Self {
            commands: tx,
            outbox,
            handle: Some(handle),
            next_seq: 1,
        }
    }

    /// Sends a command without blocking; returns its sequence number, or an error to show.
    pub fn send(&mut self, command: Command) -> Result<u64, String> {
        let seq = self.next_seq;
        match self.commands.try_send((seq, command)) {
            Ok(()) => {
                self.next_seq += 1;
                Ok(seq)
            }
            Err(TrySendError::Full(_)) => Err("the solver is busy; try again".to_string()),
            Err(TrySendError::Disconnected(_)) => Err("the solver thread has stopped".to_string()),
        }
    }

    /// Takes what the worker published since the last call (never waits on the solver for
    /// longer than it takes to swap a few pointers).
    pub fn take(&self) -> Outbox {
        let mut out = lock(&self.outbox);
        let state = out.state;
        let taken = std::mem::take(&mut *out);
        // The state, rates and error stay valid until the worker changes them.
        out.state = state;
        out.steps_per_second = taken.steps_per_second;
        out.wall_per_sim = taken.wall_per_sim;
        out.sim_per_wall = taken.sim_per_wall;
        out.ack = taken.ack;
        out.error = taken.error.clone();
        taken
    }

    pub fn is_alive(&self) -> bool {
        self.handle.as_ref().is_some_and(|h| !h.is_finished())
    }

    /// Asks the solver to stop and waits for it (it checks between steps).
    pub fn shutdown(mut self) {
        let _ = self.commands.try_send((0, Command::Quit));
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn lock(m: &Mutex<Outbox>) -> std::sync::MutexGuard<'_, Outbox> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A session of either dimension.
enum Solving {
    Plane(Session<DVec2>),
    Space(Session<DVec3>),
}

impl Solving {
    fn set_up(case: Case) -> Self {
        if case.spec.dimensions == 3 {
            Solving::Space(Session::set_up(case))
        } else {
            Solving::Plane(Session::start(case))
        }
    }

    /// Simulated time and steps so far.
    fn at(&self) -> (f64, u64) {
        match self {
            Solving::Plane(s) => (s.sim().t, s.sim().steps),
            Solving::Space(s) => (s.sim().t, s.sim().steps),
        }
    }

    fn busy(&self) -> Duration {
        match self {
            Solving::Plane(s) => s.busy(),
            Solving::Space(s) => s.busy(),
        }
    }

    fn first_sample(&self) -> Option<Vec<f64>> {
        match self {
            Solving::Plane(s) => s.series().values.first().cloned(),
            Solving::Space(s) => s.series().values.first().cloned(),
        }
    }

    /// What stands still in the picture: the plane's scene, or space seen in `plane`.
    fn scene(&self, plane: Plane) -> Scene {
        match self {
            Solving::Plane(s) => Scene::new(s.case(), s.sim()),
            Solving::Space(s) => Scene::in_space(s.case(), s.sim(), plane),
        }
    }

    fn snapshot(&self, scene: &Arc<Scene>) -> Snapshot {
        match self {
            Solving::Plane(s) => Snapshot::take(scene, s.sim()),
            Solving::Space(s) => DVec3::take(scene, s.sim()),
        }
    }

    fn step(&mut self, until: f64, outbox: &Mutex<Outbox>) -> Option<Stop> {
        match self {
            Solving::Plane(s) => s.step(until, &mut ToOutbox(outbox)),
            Solving::Space(s) => s.step(until, &mut ToOutbox(outbox)),
        }
    }
}

struct Run {
    session: Solving,
    scene: Arc<Scene>,
    /// Where the run is headed: the case's end time, then (after Space) on without end.
    until: f64,
    /// Pacing anchor: (wall instant, simulated time) when the speed or state last changed.
    anchor: (Instant, f64),
    /// Start of the window the rates are measured over: (wall instant, steps, simulated time).
    rate_window: (Instant, u64, f64),
}

/// What the session tells the explorer: each probe sample goes to the outbox.
struct ToOutbox<'a>(&'a Mutex<Outbox>);

impl<V: Probing> Observer<V> for ToOutbox<'_> {
    fn sampled(&mut self, s: &Session<V>, _: f64) -> Result<(), String> {
        let series = s.series();
        if let (Some(&t), Some(values)) = (series.times.last(), series.values.last()) {
            lock(self.0).samples.push((t, values.clone()));
        }
        Ok(())
    }
}

struct Solver {
    rx: Receiver<(u64, Command)>,
    outbox: Arc<Mutex<Outbox>>,
    run: Option<Run>,
    state: RunState,
    speed: Option<f64>,
    /// The plane a case in space is seen in.
    plane: Plane,
    last_publish: Instant,
    steps_per_second: f64,
    sim_per_wall: f64,
}

impl Solver {
    fn new(rx: Receiver<(u64, Command)>, outbox: Arc<Mutex<Outbox>>) -> Self {
        Self {
            rx,
            outbox,
            run: None,
            state: RunState::Idle,
            speed: None,
            plane: Plane::default(),
            last_publish: Instant::now(),
            steps_per_second: 0.0,
            sim_per_wall: 0.0,
        }
    }

    fn run(mut self) {
        loop {
            // Commands first, between steps. Block briefly when there is nothing to compute.
            let idle = self.state != RunState::Running || self.ahead_of_playback();
            let next = if idle {
                match self.rx.recv_timeout(Duration::from_millis(5)) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => None,
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            } else {
                self.rx.try_recv().ok()
            };
            if let Some((seq, command)) = next {
                if matches!(command, Command::Quit) {
                    return;
                }
                self.command(command);
                lock(&self.outbox).ack = seq;
                self.publish(false);
                continue;
            }
            if self.state == RunState::Running && !self.ahead_of_playback() {
                self.step();
                if self.last_publish.elapsed() >= PUBLISH_EVERY {
                    self.publish(false);
                }
            }
        }
    }

    fn ahead_of_playback(&self) -> bool {
        match (self.speed, &self.run) {
            (Some(speed), Some(run)) => {
                let (wall, t0) = run.anchor;
                run.session.at().0 >= t0 + speed * wall.elapsed().as_secs_f64()
            }
            _ => false,
        }
    }

    fn command(&mut self, command: Command) {
        match command {
            Command::Load { case, paused } => {
                self.state = RunState::Loading;
                self.publish(true);
                let until = case.spec.time.end;
                match catch_unwind(AssertUnwindSafe(|| Solving::set_up(*case))) {
                    Ok(session) => {
                        let scene = Arc::new(session.scene(self.plane));
                        let first = session.first_sample();
                        let now = Instant::now();
                        self.run = Some(Run {
                            session,
                            scene,
                            until,
                            anchor: (now, 0.0),
                            rate_window: (now, 0, 0.0),
                        });
                        self.steps_per_second = 0.0;
                        self.sim_per_wall = 0.0;
                        if let Some(values) = first {
                            lock(&self.outbox).samples.push((0.0, values));
                        }
                        self.state = if paused {
                            RunState::Paused
                        } else {
                            RunState::Running
                        };
                        lock(&self.outbox).error = None;
                    }
                    Err(panic) => self.fail(format!("cannot set up the case: {}", message(&panic))),
                }
            }
            Command::Pause => {
                if self.state == RunState::Running {
                    self.state = RunState::Paused;
                }
            }
            Command::Resume => {
                if self.state == RunState::Finished
                    && let Some(run) = &mut self.run
                {
                    // On beyond the case's end time, until paused.
                    run.until = f64::INFINITY;
                    self.state = RunState::Paused;
                }
                if self.state == RunState::Paused {
                    self.state = RunState::Running;
                    self.reanchor();
                }
            }
            Command::Step => {
                if self.state == RunState::Paused {
                    self.step();
                }
            }
            Command::Speed(speed) => {
                self.speed = speed;
                self.reanchor();
            }
            Command::View(plane) => {
                self.plane = plane;
                if let Some(run) = &mut self.run
                    && matches!(run.session, Solving::Space(_))
                {
                    run.scene = Arc::new(run.session.scene(plane));
                }
            }
            Command::Quit => {}
        }
    }

    fn reanchor(&mut self) {
        if let Some(run) = &mut self.run {
            let (t, steps) = run.session.at();
            run.anchor = (Instant::now(), t);
            run.rate_window = (Instant::now(), steps, t);
        }
    }

    /// One step of the session: the same stepping, probe samples and health checks as a headless
    /// run (the full check at every output time, density and dt at every step).
    fn step(&mut self) {
        let Some(run) = &mut self.run else { return };
        let outbox = &self.outbox;
        let until = run.until;
        let session = &mut run.session;
        let result = catch_unwind(AssertUnwindSafe(|| session.step(until, outbox)));
        let stop = match result {
            Ok(stop) => stop,
            Err(panic) => {
                self.fail(format!("the solver panicked: {}", message(&panic)));
                return;
            }
        };
        let (now_t, now_steps) = run.session.at();
        let (since, steps, t) = run.rate_window;
        let window = since.elapsed().as_secs_f64();
        if window >= 0.5 {
            self.steps_per_second = (now_steps - steps) as f64 / window;
            self.sim_per_wall = (now_t - t) / window;
            run.rate_window = (Instant::now(), now_steps, now_t);
        }
        match stop {
            None | Some(Stop::Interrupted) => {}
            Some(Stop::Reached) => {
                self.state = RunState::Finished;
                self.publish(false);
            }
            Some(Stop::Failed(e)) => {
                let e = blow_up_message(now_t, now_steps, &e);
                self.fail(e);
            }
        }
    }

    fn fail(&mut self, error: String) {
        self.state = RunState::Failed;
        lock(&self.outbox).error = Some(error);
        self.publish(false);
    }

    fn publish(&mut self, reset: bool) {
        self.last_publish = Instant::now();
        let snapshot = self.run.as_ref().map(|r| r.session.snapshot(&r.scene));
        let wall_per_sim = self.run.as_ref().map_or(0.0, |r| {
            let t = r.session.at().0;
            if t > 0.0 {
                r.session.busy().as_secs_f64() / t
            } else {
                0.0
            }
        });
        let mut out = lock(&self.outbox);
        if reset {
            out.reset = true;
            out.samples.clear();
            out.snapshot = None;
        } else if snapshot.is_some() {
            out.snapshot = snapshot;
        }
        out.state = self.state;
        out.steps_per_second = self.steps_per_second;
        out.sim_per_wall = self.sim_per_wall;
        out.wall_per_sim = wall_per_sim;
    }
}

/// A failed health check, told with the step it happened at and how to go on.
fn blow_up_message(t: f64, steps: u64, problem: &str) -> String {
    format!("the run stopped at t = {t:.5} s (step {steps}): {problem}; r restarts")
}

fn message(panic: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn wait_for(worker: &Worker, mut done: impl FnMut(&Outbox) -> bool) -> Outbox {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let out = worker.take();
            if done(&out) {
                return out;
            }
            assert!(Instant::now() < deadline, "worker did not answer in time");
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    #[test]
    fn a_non_finite_state_is_reported() {
        let case = Case::load(Path::new("cases/still_water.toml"))
            .unwrap()
            .with_dx(0.02)
            .unwrap();
        let mut sim = case.build();
        let health = crate::health::Health::new(&case, &sim);
        assert!(health.check(&sim).is_ok());
        sim.fluid.vel[3].x = f64::NAN;
        let e = blow_up_message(sim.t, sim.steps, &health.check(&sim).unwrap_err());
        assert!(e.contains("non-finite") && e.contains("r restarts"), "{e}");
    }

    #[test]
    fn runs_pauses_steps_and_quits() {
        let case = Case::load(Path::new("cases/still_water.toml"))
            .unwrap()
            .with_dx(0.01)
            .unwrap();
        let mut w = Worker::spawn();
        w.send(Command::Load {
            case: Box::new(case),
            paused: false,
        })
        .unwrap();
        let out = wait_for(&w, |o| o.snapshot.as_ref().is_some_and(|s| s.steps > 20));
        assert_eq!(out.state, RunState::Running);
        let seq = w.send(Command::Pause).unwrap();
        let out = wait_for(&w, |o| o.ack >= seq);
        assert_eq!(out.state, RunState::Paused);
        let paused_at = out.snapshot.expect("a snapshot on pause").steps;
        std::thread::sleep(Duration::from_millis(50));
        let seq = w.send(Command::Step).unwrap();
        let out = wait_for(&w, |o| o.ack >= seq);
        assert_eq!(out.snapshot.unwrap().steps, paused_at + 1);
        w.shutdown();
    }

    #[test]
    fn runs_a_case_in_space_and_switches_its_plane() {
        let case = Case::load(Path::new("cases/dam_break_3d.toml"))
            .unwrap()
            .with_dx(0.055)
            .unwrap();
        let probes = case.spec.probes.len();
        let mut w = Worker::spawn();
        w.send(Command::Load {
            case: Box::new(case),
            paused: false,
        })
        .unwrap();
        let mut samples = Vec::new();
        let out = wait_for(&w, |o| {
            samples.extend(o.samples.iter().map(|s| s.1.len()));
            o.snapshot.as_ref().is_some_and(|s| s.steps > 5)
        });
        assert_eq!(out.state, RunState::Running, "{:?}", out.error);
        let snap = out.snapshot.unwrap();
        // From the side, each particle with its depth y behind the picture.
        let view = snap.scene.space.expect("a scene in space");
        assert_eq!(view.plane, Plane::Side);
        assert_eq!(snap.depth.len(), snap.pos.len());
        assert!(snap.pos.len() > 3000, "{}", snap.pos.len());
        assert!(
            snap.pos
                .iter()
                .all(|p| p.x > 0.0 && p.x < 3.22 && p.y > 0.0)
        );
        // The probes go to the graph as in the plane: the first sample at t = 0, all of them.
        assert!(!samples.is_empty() && samples.iter().all(|&n| n == probes));
        // Paused, the view key still shows the state in the new plane.
        let seq = w.send(Command::Pause).unwrap();
        wait_for(&w, |o| o.ack >= seq);
        for plane in [Plane::End, Plane::Top, Plane::Side] {
            let seq = w.send(Command::View(plane)).unwrap();
            // (A snapshot published before the command may still wait in the outbox.)
            let out = wait_for(&w, |o| {
                o.ack >= seq
                    && o.snapshot
                        .as_ref()
                        .is_some_and(|s| s.scene.space.is_some_and(|v| v.plane == plane))
            });
            let snap = out.snapshot.unwrap();
            assert_eq!(out.state, RunState::Paused);
            let width = [3.22, 1.0, 3.22][Plane::ALL.iter().position(|p| *p == plane).unwrap()];
            assert_eq!(snap.scene.domain.width, width);
        }
        w.shutdown();
    }
}
