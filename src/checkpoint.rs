//! Checkpoints: the full state of a run (solver, probe series so far, health accounting) in one
//! file, so that `sphlab resume` continues it and ends with the same files, bit for bit, as a
//! run that was never stopped.
//!
//! The format is a small little-endian binary: a magic word and version, then fields in a fixed
//! order, each vector with its length, and a CRC-32 of everything before it. A damaged, truncated
//! or foreign file is one clear error message, never a panic and never a run that goes wrong
//! later. The case travels inside (its text and the files it names), so a run resumes from any
//! folder, or on another machine from a copy of its output folder.

use crate::case::{Case, CaseError};
use crate::health::HealthState;
use crate::probes::ProbeSeries;
use crate::sph::effects::air::{AirPhaseState, AirPhaseView};
use crate::sph::effects::entrapped_air::TrappedAirState;
use crate::sph::neighbours::{NeighbourState, NeighbourView};
use crate::sph::particles::{Departures, ParticleArrays, ParticleArraysView};
use crate::sph::rigid::RigidState;
use crate::sph::{DensityExtreme, RunStats, SolverState, SolverView};
use glam::DVec2;
use std::io::Write;
use std::path::Path;

const MAGIC: &[u8; 8] = b"SPHLABCK";
/// 2: the neighbour grid and the fluid's cell ranges (sphlab with neighbour lists);
/// 3: and the count of list rebuilds;
/// 4: each particle's displacement since the last rebuild, instead of one bound for all;
/// 5: the texts of the files the case names, and a CRC-32 at the end;
/// 6: the time of the last list rebuild (where moving walls stood then);
/// 7: cells numbered by columns in a grid wider than tall (the fluid's cell ranges change meaning);
/// 8: the map of the trapped air and the air of each cavity (`entrapped_air`);
/// 9: the air particles, their grid and displacements (`air`).
const VERSION: u32 = 11;
/// File name of a run's checkpoint inside its output folder.
pub const FILE: &str = "checkpoint.bin";

/// Everything a resumed run needs besides the case file.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// Where the case was read from, for the record.
    pub case_path: String,
    /// The case file's text as it was read: what the run resumes with.
    pub case_source: String,
    /// The texts of the files the case names (its datasets), by the name it gives them.
    pub case_data: Vec<(String, String)>,
    pub dx: f64,
    pub solver: SolverState,
    pub health: HealthState,
    /// Index of the next output sample (its time is k · output_interval).
    pub next_sample: u64,
    pub series: ProbeSeries,
    pub mass_start: f64,
    pub max_energy_growth: f64,
    /// Wall-clock seconds spent before this checkpoint, so that run.json adds them up.
    pub wall_seconds: f64,
}

impl Checkpoint {
    /// The case the run was made of, at its spacing, from the texts the checkpoint carries:
    /// nothing is read from disk.
    pub fn case(&self) -> Result<Case, CaseError> {
        Case::from_texts(
            Path::new(&self.case_path),
            &self.case_source,
            &self.case_data,
        )?
        .with_dx(self.dx)
    }

    /// The checkpoint as borrowed data, for writing.
    pub fn view(&self) -> CheckpointView<'_> {
        CheckpointView {
            case_path: self.case_path.as_str().into(),
            case_source: &self.case_source,
            case_data: &self.case_data,
            dx: self.dx,
            solver: self.solver.view(),
            health: self.health,
            next_sample: self.next_sample,
            series: &self.series,
            mass_start: self.mass_start,
            max_energy_growth: self.max_energy_growth,
            wall_seconds: self.wall_seconds,
        }
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        self.view().to_bytes()
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err("not a sphlab checkpoint".into());
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != VERSION {
            return Err(format!(
                "checkpoint format {version}, this sphlab reads format {VERSION} (resume it with \
                 the sphlab that wrote it)"
            ));
        }
        let (body, crc) = bytes.split_at(bytes.len().saturating_sub(4).max(12));
        if crc.len() != 4 || crc32fast::hash(body) != u32::from_le_bytes(crc.try_into().expect("4"))
        {
            return Err(
                "the checkpoint is damaged: its checksum does not match its contents (the file \
                 was altered or cut short)"
                    .into(),
            );
        }
        let mut r = Reader {
            bytes: body,
            at: 12,
        };
        let case_path = r.str()?;
        let case_source = r.str()?;
        let files = r.len(16)?;
        let mut case_data = Vec::with_capacity(files);
        for _ in 0..files {
            case_data.push((r.str()?, r.str()?));
        }
        let dx = r.f64()?;
        let fluid = r.particles()?;
        let (t, dt, max_speed) = (r.f64()?, r.f64()?, r.f64()?);
        let steps = r.u64()?;
        let (dt_min, dt_max, max_density_error, deviation) =
            (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
        let worst_id = r.u32()?;
        let (wx, wy, wt) = (r.f64()?, r.f64()?, r.f64()?);
        let neighbours = r.neighbours()?;
        let air = TrappedAirState {
            labels: r.u32s()?,
            a0: r.f64s()?,
        };
        let air_phase = match r.u64()? {
            0 => None,
            1 => {
                let state = AirPhaseState {
                    gas: r.particles()?,
                    neighbours: r.neighbours()?,
                    max_density_error: r.f64()?,
                };
                if !state.gas.consistent() {
                    return Err(
                        "the checkpoint is inconsistent (air arrays of different lengths)".into(),
                    );
                }
                Some(state)
            }
            _ => return Err("the checkpoint is damaged (its air flag is neither 0 nor 1)".into()),
        };
        let left = Departures {
            particles: r.u64()?,
            over_left: r.u64()?,
            energy: r.f64()?,
            first: r.f64()?,
            last: r.f64()?,
        };
        let mut bodies = [Vec::new(), Vec::new()];
        for states in &mut bodies {
            for _ in 0..r.len(72)? {
                let v = r.f64s_fixed::<9>()?;
                states.push(RigidState {
                    centre: DVec2::new(v[0], v[1]),
                    angle: v[2],
                    vel: DVec2::new(v[3], v[4]),
                    omega: v[5],
                    acc: DVec2::new(v[6], v[7]),
                    alpha: v[8],
                });
            }
        }
        let [bodies, bodies_at_build] = bodies;
        let health = HealthState {
            energy_start: r.f64()?,
            work: r.f64()?,
            dt_start: r.f64()?,
        };
        let next_sample = r.u64()?;
        let probes = r.len(8)?;
        let names = (0..probes)
            .map(|_| r.str())
            .collect::<Result<Vec<_>, _>>()?;
        let times = r.f64s()?;
        let mut values = Vec::with_capacity(times.len());
        for _ in 0..times.len() {
            values.push(r.f64s()?);
        }
        let (mass_start, max_energy_growth, wall_seconds) = (r.f64()?, r.f64()?, r.f64()?);
        if !fluid.consistent() || r.at != body.len() {
            return Err("the checkpoint is inconsistent (arrays of different lengths)".into());
        }
        Ok(Self {
            case_path,
            case_source,
            case_data,
            dx,
            solver: SolverState {
                fluid,
                t,
                dt,
                steps,
                max_speed,
                stats: RunStats {
                    dt_min,
                    dt_max,
                    max_density_error,
                    worst_density: DensityExtreme {
                        deviation,
                        id: worst_id,
                        pos: DVec2::new(wx, wy),
                        t: wt,
                    },
                },
                neighbours,
                air,
                air_phase,
                left,
                bodies,
                bodies_at_build,
            },
            health,
            next_sample,
            series: ProbeSeries {
                names,
                times,
                values,
            },
            mass_start,
            max_energy_growth,
            wall_seconds,
        })
    }
}

/// What a checkpoint holds, borrowed from where it lives: a running session (so that writing one
/// copies nothing: the particles stream from the solver's own arrays to the file) or a
/// [`Checkpoint`] read back. The one place that knows the order of the fields for writing.
pub struct CheckpointView<'a> {
    pub case_path: std::borrow::Cow<'a, str>,
    pub case_source: &'a str,
    pub case_data: &'a [(String, String)],
    pub dx: f64,
    pub solver: SolverView<'a>,
    pub health: HealthState,
    pub next_sample: u64,
    pub series: &'a ProbeSeries,
    pub mass_start: f64,
    pub max_energy_growth: f64,
    pub wall_seconds: f64,
}

impl CheckpointView<'_> {
    /// An owned copy.
    pub fn to_checkpoint(&self) -> Checkpoint {
        Checkpoint {
            case_path: self.case_path.to_string(),
            case_source: self.case_source.to_string(),
            case_data: self.case_data.to_vec(),
            dx: self.dx,
            solver: self.solver.to_state(),
            health: self.health,
            next_sample: self.next_sample,
            series: self.series.clone(),
            mass_start: self.mass_start,
            max_energy_growth: self.max_energy_growth,
            wall_seconds: self.wall_seconds,
        }
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        self.write_to(&mut bytes)
            .expect("writing to memory does not fail");
        bytes
    }

    /// Writes the checkpoint to `out` as it goes (buffer `out` for a file), then its CRC-32.
    pub fn write_to(&self, out: &mut impl Write) -> std::io::Result<()> {
        let mut w = Writer {
            out,
            crc: crc32fast::Hasher::new(),
        };
        w.bytes(MAGIC)?;
        w.u32(VERSION)?;
        w.str(&self.case_path)?;
        w.str(self.case_source)?;
        w.u64(self.case_data.len() as u64)?;
        for (name, text) in self.case_data {
            w.str(name)?;
            w.str(text)?;
        }
        w.f64(self.dx)?;
        let s = &self.solver;
        w.particles(&s.fluid)?;
        for v in [s.t, s.dt, s.max_speed] {
            w.f64(v)?;
        }
        w.u64(s.steps)?;
        let st = &s.stats;
        let wd = &st.worst_density;
        for v in [st.dt_min, st.dt_max, st.max_density_error, wd.deviation] {
            w.f64(v)?;
        }
        w.u32(wd.id)?;
        for v in [wd.pos.x, wd.pos.y, wd.t] {
            w.f64(v)?;
        }
        w.neighbours(&s.neighbours)?;
        w.u32s(s.air_labels)?;
        w.f64s(s.air_a0)?;
        match &s.air_phase {
            None => w.u64(0)?,
            Some(a) => {
                w.u64(1)?;
                w.air_phase(a)?;
            }
        }
        let l = &s.left;
        w.u64(l.particles)?;
        w.u64(l.over_left)?;
        for v in [l.energy, l.first, l.last] {
            w.f64(v)?;
        }
        for states in [&s.bodies[..], s.bodies_at_build] {
            w.u64(states.len() as u64)?;
            for b in states {
                let (c, v, a) = (b.centre, b.vel, b.acc);
                for x in [c.x, c.y, b.angle, v.x, v.y, b.omega, a.x, a.y, b.alpha] {
                    w.f64(x)?;
                }
            }
        }
        let h = &self.health;
        for v in [h.energy_start, h.work, h.dt_start] {
            w.f64(v)?;
        }
        w.u64(self.next_sample)?;
        w.u64(self.series.names.len() as u64)?;
        for n in &self.series.names {
            w.str(n)?;
        }
        w.f64s(&self.series.times)?;
        for row in &self.series.values {
            w.f64s(row)?;
        }
        for v in [self.mass_start, self.max_energy_growth, self.wall_seconds] {
            w.f64(v)?;
        }
        let crc = w.crc.finalize();
        w.out.write_all(&crc.to_le_bytes())
    }
}

/// Writes little-endian fields through to `out`, keeping the CRC-32 of everything written.
struct Writer<'a, W: Write> {
    out: &'a mut W,
    crc: crc32fast::Hasher,
}

impl<W: Write> Writer<'_, W> {
    fn bytes(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.crc.update(b);
        self.out.write_all(b)
    }
    fn u32(&mut self, v: u32) -> std::io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    fn u64(&mut self, v: u64) -> std::io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    fn f64(&mut self, v: f64) -> std::io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    fn str(&mut self, s: &str) -> std::io::Result<()> {
        self.u64(s.len() as u64)?;
        self.bytes(s.as_bytes())
    }
    fn u32s(&mut self, v: &[u32]) -> std::io::Result<()> {
        self.u64(v.len() as u64)?;
        v.iter().try_for_each(|&x| self.u32(x))
    }
    fn f64s(&mut self, v: &[f64]) -> std::io::Result<()> {
        self.u64(v.len() as u64)?;
        v.iter().try_for_each(|&x| self.f64(x))
    }
    /// A neighbour search's grid, cell ranges, displacements (f32, written as f64 exactly to
    /// keep one vector format), rebuild count and last build time.
    fn neighbours(&mut self, nb: &NeighbourView<'_>) -> std::io::Result<()> {
        for v in [nb.grid_lo.x, nb.grid_lo.y, nb.grid_hi.x, nb.grid_hi.y] {
            self.f64(v)?;
        }
        self.u32s(nb.fluid_cells)?;
        self.u64(nb.displacement.len() as u64)?;
        for d in nb.displacement {
            self.f64(f64::from(d.x))?;
            self.f64(f64::from(d.y))?;
        }
        self.u64(nb.rebuilds)?;
        self.f64(nb.built_at)
    }
    fn particles(&mut self, p: &ParticleArraysView<'_>) -> std::io::Result<()> {
        self.vec2s(p.pos)?;
        self.vec2s(p.vel)?;
        self.f64s(p.rho)?;
        self.u32s(p.id)?;
        self.vec2s(p.acc)?;
        self.f64s(p.drho)
    }
    fn air_phase(&mut self, a: &AirPhaseView<'_>) -> std::io::Result<()> {
        self.particles(&a.gas)?;
        self.neighbours(&a.neighbours)?;
        self.f64(a.max_density_error)
    }
    fn vec2s(&mut self, v: &[DVec2]) -> std::io::Result<()> {
        self.u64(v.len() as u64)?;
        v.iter().try_for_each(|p| {
            self.f64(p.x)?;
            self.f64(p.y)
        })
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or("the checkpoint is truncated")?;
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64s_fixed<const N: usize>(&mut self) -> Result<[f64; N], String> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }
    /// A length prefix, refused if the rest of the file cannot hold that many items.
    fn len(&mut self, item_bytes: usize) -> Result<usize, String> {
        let n = self.u64()?;
        let left = (self.bytes.len() - self.at) as u64;
        if n.saturating_mul(item_bytes as u64) > left {
            return Err("the checkpoint is truncated".into());
        }
        Ok(n as usize)
    }
    fn str(&mut self) -> Result<String, String> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| "the checkpoint is corrupt".into())
    }
    fn u32s(&mut self) -> Result<Vec<u32>, String> {
        let n = self.len(4)?;
        (0..n).map(|_| self.u32()).collect()
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    fn vec2s(&mut self) -> Result<Vec<DVec2>, String> {
        let n = self.len(16)?;
        (0..n)
            .map(|_| Ok(DVec2::new(self.f64()?, self.f64()?)))
            .collect()
    }
    fn particles(&mut self) -> Result<ParticleArrays, String> {
        Ok(ParticleArrays {
            pos: self.vec2s()?,
            vel: self.vec2s()?,
            rho: self.f64s()?,
            id: self.u32s()?,
            acc: self.vec2s()?,
            drho: self.f64s()?,
        })
    }
    fn neighbours(&mut self) -> Result<NeighbourState, String> {
        Ok(NeighbourState {
            grid_lo: DVec2::new(self.f64()?, self.f64()?),
            grid_hi: DVec2::new(self.f64()?, self.f64()?),
            fluid_cells: self.u32s()?,
            displacement: self.vec2s()?.iter().map(|d| d.as_vec2()).collect(),
            rebuilds: self.u64()?,
            built_at: self.f64()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn sample() -> Checkpoint {
        Checkpoint {
            case_path: "cases/x.toml".into(),
            case_source: "name = \"x\"\n".into(),
            case_data: vec![("data/a.csv".into(), "# from a paper\nt,z\n0,1\n".into())],
            dx: 0.01,
            solver: SolverState {
                fluid: ParticleArrays {
                    pos: vec![DVec2::new(0.1, 0.2), DVec2::new(f64::MIN_POSITIVE, -0.0)],
                    vel: vec![DVec2::ZERO, DVec2::new(1.0, -1.0)],
                    rho: vec![1000.0, 1000.5],
                    id: vec![7, 3],
                    acc: vec![DVec2::new(0.0, -9.81); 2],
                    drho: vec![0.25, -0.125],
                },
                t: 0.1,
                dt: 1e-4,
                steps: 1000,
                max_speed: 0.5,
                stats: RunStats {
                    dt_min: 9e-5,
                    dt_max: 1.1e-4,
                    max_density_error: 0.01,
                    worst_density: DensityExtreme {
                        deviation: -0.01,
                        id: 3,
                        pos: DVec2::new(0.3, 0.0),
                        t: 0.05,
                    },
                },
                neighbours: NeighbourState {
                    grid_lo: DVec2::new(-0.1, -0.1),
                    grid_hi: DVec2::new(0.5, 0.4),
                    fluid_cells: vec![0, 0, 1, 2, 2],
                    displacement: vec![Vec2::new(1e-4, -2.5e-5), Vec2::ZERO],
                    rebuilds: 17,
                    built_at: 0.125,
                },
                air: TrappedAirState {
                    labels: vec![u32::MAX, 0, u32::MAX - 1],
                    a0: vec![2.5e-3],
                },
                air_phase: Some(AirPhaseState {
                    gas: ParticleArrays {
                        pos: vec![DVec2::new(0.1, 0.3)],
                        vel: vec![DVec2::new(-0.5, 0.25)],
                        rho: vec![1.2001],
                        id: vec![7],
                        acc: vec![DVec2::new(0.0, -9.81)],
                        drho: vec![1e-3],
                    },
                    neighbours: NeighbourState {
                        grid_lo: DVec2::new(-0.1, -0.1),
                        grid_hi: DVec2::new(0.5, 0.4),
                        fluid_cells: vec![0, 0, 1, 1, 1],
                        displacement: vec![Vec2::new(2e-4, 0.0)],
                        rebuilds: 5,
                        built_at: 0.1,
                    },
                    max_density_error: 2e-3,
                }),
                left: Departures {
                    particles: 3,
                    over_left: 1,
                    energy: 0.75,
                    first: 0.05,
                    last: 0.09,
                },
                bodies: vec![RigidState {
                    centre: DVec2::new(0.2, 0.3),
                    angle: 0.01,
                    vel: DVec2::new(0.1, -0.2),
                    omega: 0.5,
                    acc: DVec2::new(0.0, -1.0),
                    alpha: 2.0,
                }],
                bodies_at_build: vec![RigidState::default()],
            },
            health: HealthState {
                energy_start: 12.5,
                work: 0.5,
                dt_start: 1e-4,
            },
            next_sample: 11,
            series: ProbeSeries {
                names: vec!["front".into(), "y1".into()],
                times: vec![0.0, 0.05],
                values: vec![vec![0.1, f64::NAN], vec![0.2, 0.3]],
            },
            mass_start: 2.0,
            max_energy_growth: 0.001,
            wall_seconds: 3.5,
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let c = sample();
        let back = Checkpoint::from_bytes(&c.to_bytes()).unwrap();
        // NaN ≠ NaN: compare the bit patterns through a second encoding.
        assert_eq!(back.to_bytes(), c.to_bytes());
        assert_eq!(back.solver, c.solver);
        assert!(back.series.values[0][1].is_nan());
    }

    #[test]
    fn damaged_files_are_errors_not_panics() {
        let bytes = sample().to_bytes();
        for cut in [0, 5, 8, 12, 40, bytes.len() / 2, bytes.len() - 1] {
            assert!(
                Checkpoint::from_bytes(&bytes[..cut]).is_err(),
                "cut at {cut}"
            );
        }
        let mut foreign = bytes.clone();
        foreign[0] = b'X';
        assert!(
            Checkpoint::from_bytes(&foreign)
                .unwrap_err()
                .contains("not a sphlab")
        );
        let mut huge = bytes.clone();
        // The first string length: claim more bytes than the file has.
        huge[12..20].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(Checkpoint::from_bytes(&huge).is_err());
        let mut longer = bytes;
        longer.push(0);
        assert!(Checkpoint::from_bytes(&longer).is_err());
    }

    #[test]
    fn every_flipped_bit_is_caught() {
        let bytes = sample().to_bytes();
        for k in 0..bytes.len() * 8 {
            let mut flipped = bytes.clone();
            flipped[k / 8] ^= 1 << (k % 8);
            let e = Checkpoint::from_bytes(&flipped).unwrap_err();
            let expected = if k < 64 {
                "not a sphlab"
            } else if k < 96 {
                "format"
            } else {
                "damaged"
            };
            assert!(e.contains(expected), "bit {k}: {e}");
        }
        // 64 bytes overwritten in the middle, as the issue found accepted before.
        let mut scribbled = bytes.clone();
        let mid = bytes.len() / 2;
        for b in &mut scribbled[mid..mid + 64] {
            *b = !*b;
        }
        assert!(
            Checkpoint::from_bytes(&scribbled)
                .unwrap_err()
                .contains("damaged")
        );
    }
}
