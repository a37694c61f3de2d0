//! Air trapped by the water, without air particles: each cavity the water closes (see
//! [`crate::sph::cavities`]) keeps the air it enclosed, compressed adiabatically, and pushes on
//! the water around it. What single-phase SPH lacks when a plunging jet traps a bubble (the
//! seed paper's Fig. 9); an open cavity (air that can still escape) holds nothing up.

use super::{Effect, EffectInfo, Invalid, positive};
use crate::sph::cavities::{AirMap, OPEN_AIR, Opening, SOLID, Spread, WATER};
use crate::sph::kernel::Kernel;
use crate::sph::neighbours::Neighbourhood;
use glam::DVec2;
use rayon::prelude::*;
use serde::Deserialize;

macro_rules! equation {
    () => {
        "p_b = p_atm [(A0/A)^γ − 1] in a cavity that closed with area A0; water next to it: \
         a_i += (2 p̄_i/ρ_i) Σ_j V_j ∇_i W_ij (fluid and walls), p̄_i the kernel mean of the \
         air's pressure over the air in i's support"
    };
}

#[doc = concat!("`[effects.entrapped_air]`: ", equation!(), ".")]
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntrappedAir {
    /// The air's pressure when a cavity closes [Pa].
    #[serde(default = "default_p_atm")]
    pub p_atm: f64,
    /// The ratio of the air's specific heats (1.4 for air): compression too fast to exchange
    /// heat with the water.
    #[serde(default = "default_gamma")]
    pub gamma: f64,
    /// Time steps between two maps of the cavities; their areas, hence their pressures, are
    /// measured at every step.
    #[serde(default = "default_every")]
    pub every: u32,
    /// The smallest cavity that is air [m²]; default 16 dx². Smaller ones are gaps in the
    /// interpolation between particles, which open and close as the particles move.
    #[serde(default)]
    pub min_area: Option<f64>,
}

fn default_p_atm() -> f64 {
    101_325.0
}

fn default_gamma() -> f64 {
    1.4
}

fn default_every() -> u32 {
    10
}

impl Effect for EntrappedAir {
    const INFO: EffectInfo = EffectInfo {
        name: "entrapped_air",
        label: "entrapped air",
        short: "air",
        summary: "air the water encloses keeps its volume, compressed adiabatically",
        equation: equation!(),
        source: "p V^γ = const (adiabatic gas); the missing part of the kernel's support \
                 carries the air's pressure, as in the SPH pressure gradient (Monaghan 1992)",
        switch: Some('b'),
        required: None,
    };

    fn validate(&self) -> Result<(), Invalid> {
        positive("p_atm", self.p_atm)?;
        if !(self.gamma.is_finite() && self.gamma >= 1.0 && self.gamma <= 5.0 / 3.0) {
            return Err((
                "gamma".into(),
                format!(
                    "must lie between 1 (isothermal) and 5/3 (monatomic gas), got {}",
                    self.gamma
                ),
            ));
        }
        if self.every == 0 {
            return Err(("every".into(), "must be at least 1 step".into()));
        }
        match self.min_area {
            Some(a) => positive("min_area", a),
            None => Ok(()),
        }
    }

    fn values(&self) -> String {
        format!(
            "p_atm = {} Pa, γ = {}, mapped every {} steps",
            self.p_atm, self.gamma, self.every
        )
    }
}

impl EntrappedAir {
    /// The gauge pressure of air closed in at area a0 and now at area a [Pa]: adiabatic,
    /// p V^γ = const, per unit depth in 2D.
    pub fn pressure(&self, a0: f64, a: f64) -> f64 {
        self.p_atm * ((a0 / a).powf(self.gamma) - 1.0)
    }

    /// The work done on that air from a0 to a, ∫ p dA from a to a0 [J per metre of depth]: the
    /// energy it gives back to the water as it expands again.
    pub fn stored_energy(&self, a0: f64, a: f64) -> f64 {
        let g = self.gamma;
        let gas = if g == 1.0 {
            a0 * (a0 / a).ln()
        } else {
            a0 * ((a0 / a).powf(g - 1.0) - 1.0) / (g - 1.0)
        };
        self.p_atm * (gas - (a0 - a))
    }
}

/// What a run keeps of its trapped air between steps: the last map of the cavities and the
/// area each one's air would fill at atmospheric pressure (NaN: a gap too small to be air).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrappedAirState {
    pub labels: Vec<u32>,
    pub a0: Vec<f64>,
}

/// The cavities of a run and the air in them.
#[derive(Clone, Debug)]
pub struct TrappedAir {
    params: EntrappedAir,
    region: [f64; 4],
    opening: Opening,
    cell: f64,
    min_area: f64,
    /// The kernel's support radius [m]: how far from a cavity its air pushes.
    reach: f64,
    map: AirMap,
    /// Per cavity of the map: its air's area at atmospheric pressure, NaN if it holds none.
    a0: Vec<f64>,
    /// The cells over which each cavity's area is measured: its own and the water cells
    /// beside them, (cell, cavity).
    edge: Vec<(u32, u32)>,
    /// Per cavity: its area now [m²] and its gauge pressure [Pa].
    area: Vec<f64>,
    pressure: Vec<f64>,
    /// The cells from which a particle's support may reach a cavity with air.
    near: Vec<bool>,
}

/// A cavity now, for probes and pictures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bubble {
    pub area: f64,
    pub a0: f64,
    pub pressure: f64,
    /// The mean of its cells' centres [m].
    pub centre: DVec2,
}

impl TrappedAir {
    /// No cavities yet, over the tank `region`, on cells of side dx; `reach` is the kernel's
    /// support radius.
    pub fn new(
        params: EntrappedAir,
        region: [f64; 4],
        opening: Opening,
        dx: f64,
        reach: f64,
    ) -> Self {
        let min_area = params.min_area.unwrap_or(16.0 * dx * dx);
        let map = AirMap::empty(region, dx);
        Self {
            params,
            region,
            opening,
            cell: dx,
            min_area,
            reach,
            map,
            a0: Vec::new(),
            edge: Vec::new(),
            area: Vec::new(),
            pressure: Vec::new(),
            near: Vec::new(),
        }
    }

    /// Takes up a saved map; [`TrappedAir::measure`] then gives the pressures.
    pub fn restore(&mut self, s: TrappedAirState) -> Result<(), String> {
        let cells = self.map.nx * self.map.ny;
        let cavities = s.labels.iter().filter(|&&l| l < OPEN_AIR).max();
        let count = cavities.map_or(0, |&l| l as usize + 1);
        if s.labels.len() != cells || count > s.a0.len() {
            return Err(format!(
                "the checkpoint's map of the trapped air has {} cells and {} cavities, the case \
                 maps {cells} cells",
                s.labels.len(),
                s.a0.len()
            ));
        }
        self.map.labels = s.labels;
        self.map.cavities = s.a0.len();
        self.a0 = s.a0;
        self.edges();
        self.near();
        Ok(())
    }

    /// The cavities now: area, area at atmospheric pressure, pressure; those with air only.
    pub fn bubbles(&self) -> Vec<Bubble> {
        let mut sums = vec![(DVec2::ZERO, 0usize); self.a0.len()];
        for (k, &l) in self.map.labels.iter().enumerate() {
            if l < OPEN_AIR {
                sums[l as usize].0 += self.map.centre(k);
                sums[l as usize].1 += 1;
            }
        }
        (0..self.a0.len())
            .filter(|&k| !self.a0[k].is_nan())
            .map(|k| Bubble {
                area: self.area[k],
                a0: self.a0[k],
                pressure: self.pressure[k],
                centre: sums[k].0 / sums[k].1.max(1) as f64,
            })
            .collect()
    }

    /// The cells of the cavities that hold air, as runs along rows, [x0, x1, y0, y1] [m]: what
    /// pictures shade.
    pub fn runs(&self) -> Vec<[f64; 4]> {
        let map = &self.map;
        let with_air = |k: usize| self.holds_air(map.labels[k]);
        let mut runs = Vec::new();
        for j in 0..map.ny {
            let mut i = 0;
            while i < map.nx {
                if !with_air(j * map.nx + i) {
                    i += 1;
                    continue;
                }
                let start = i;
                while i < map.nx && with_air(j * map.nx + i) {
                    i += 1;
                }
                let (o, c) = (map.origin, map.cell);
                let y0 = o.y + j as f64 * c.y;
                runs.push([o.x + start as f64 * c.x, o.x + i as f64 * c.x, y0, y0 + c.y]);
            }
        }
        runs
    }

    /// Whether a cell with this label lies in a cavity that holds air.
    fn holds_air(&self, label: u32) -> bool {
        label < OPEN_AIR && !self.a0[label as usize].is_nan()
    }

    /// The pressure of the trapped air at x, if x lies in a cavity with air.
    pub fn pressure_at(&self, x: DVec2) -> Option<f64> {
        let l = self.map.labels[self.map.cell_of(x)?];
        self.holds_air(l).then(|| self.pressure[l as usize])
    }

    /// The elastic energy of all the trapped air [J per metre of depth].
    pub fn stored_energy(&self) -> f64 {
        self.a0
            .iter()
            .zip(&self.area)
            .filter(|(a0, _)| !a0.is_nan())
            .map(|(&a0, &a)| self.params.stored_energy(a0, a))
            .sum()
    }

    /// Per cavity of the map: the area its air would fill at atmospheric pressure (NaN: none).
    pub fn a0(&self) -> &[f64] {
        &self.a0
    }

    /// The map of the cavities.
    pub fn map(&self) -> &AirMap {
        &self.map
    }

    /// One step's work, at the force evaluation: every `every` steps a new map (cavities that
    /// closed, merged, split or opened), at every step each cavity's area and pressure, then the
    /// push of the air on the water around it, added to `acc`.
    pub fn act<K: Kernel>(
        &mut self,
        step: u64,
        spread: &Spread<K>,
        nb: &Neighbourhood,
        acc: &mut [DVec2],
    ) {
        if step.is_multiple_of(u64::from(self.params.every)) || self.map.labels.is_empty() {
            self.remap(spread, nb);
        } else {
            self.measure(spread, nb);
        }
        if self.pressure.iter().any(|&p| p != 0.0) {
            self.push(spread, nb, acc);
        }
    }

    /// A new map, each cavity's air carried over from the cavities of the old map it overlaps
    /// (shared between the new ones in proportion to their overlaps: merging adds the air,
    /// splitting divides it); a cavity overlapping none closes on atmospheric air now.
    fn remap<K: Kernel>(&mut self, spread: &Spread<K>, nb: &Neighbourhood) {
        let new = AirMap::scan(spread, self.region, self.cell, self.opening);
        let (old_labels, old_a0) = (&self.map.labels, &self.a0);
        // (new, old, cells in common), for the old cavities with air.
        let mut overlap: Vec<(u32, u32, u32)> = Vec::new();
        if !old_labels.is_empty() {
            let mut pairs: Vec<(u32, u32)> = new
                .labels
                .iter()
                .zip(old_labels)
                .filter(|&(&n, &o)| n < OPEN_AIR && o < OPEN_AIR && !old_a0[o as usize].is_nan())
                .map(|(&n, &o)| (n, o))
                .collect();
            pairs.sort_unstable();
            for (n, o) in pairs {
                match overlap.last_mut() {
                    Some(last) if last.0 == n && last.1 == o => last.2 += 1,
                    _ => overlap.push((n, o, 1)),
                }
            }
        }
        let mut of_old = vec![0u32; old_a0.len()];
        for &(_, o, c) in &overlap {
            of_old[o as usize] += c;
        }
        let mut a0 = vec![f64::NAN; new.cavities];
        for &(n, o, c) in &overlap {
            let share = old_a0[o as usize] * f64::from(c) / f64::from(of_old[o as usize]);
            let a = &mut a0[n as usize];
            *a = if a.is_nan() { share } else { *a + share };
        }
        self.map = new;
        self.edges();
        let area = self.areas(spread, nb);
        for (a0, &area) in a0.iter_mut().zip(&area) {
            *a0 = if !a0.is_nan() {
                // Air squeezed below a quarter of the smallest cavity has left the grid's reach.
                if area < 0.25 * self.min_area {
                    f64::NAN
                } else {
                    *a0
                }
            } else if area >= self.min_area {
                area
            } else {
                f64::NAN
            };
        }
        self.a0 = a0;
        self.near();
        self.set_areas(area);
    }

    /// The cells over which each cavity's area is measured: its own and the water beside them.
    fn edges(&mut self) {
        let map = &self.map;
        let mut edge = Vec::new();
        for k in 0..map.nx * map.ny {
            let l = map.labels[k];
            if l < OPEN_AIR {
                edge.push((k as u32, l));
            } else if l == WATER {
                let mut beside: Vec<u32> = map
                    .sides(k)
                    .into_iter()
                    .flatten()
                    .map(|s| map.labels[s])
                    .filter(|&s| s < OPEN_AIR)
                    .collect();
                beside.sort_unstable();
                beside.dedup();
                edge.extend(beside.into_iter().map(|c| (k as u32, c)));
            }
        }
        self.edge = edge;
    }

    /// The cells within a support and a cell of a cavity with air: a particle moves less than
    /// a cell between two maps.
    fn near(&mut self) {
        let map = &self.map;
        let mut near = vec![false; map.nx * map.ny];
        let r = self.reach + map.cell.max_element();
        for k in 0..map.nx * map.ny {
            if self.holds_air(map.labels[k])
                && let Some((is, js)) = map.cells_near(map.centre(k), r)
            {
                for j in js {
                    for i in is.clone() {
                        near[j * map.nx + i] = true;
                    }
                }
            }
        }
        self.near = near;
    }

    /// Each cavity's area and pressure now.
    pub fn measure<K: Kernel>(&mut self, spread: &Spread<K>, nb: &Neighbourhood) {
        let area = self.areas(spread, nb);
        self.set_areas(area);
    }

    /// Each cavity's area, Σ (1 − c) over its cells and the water cells beside them (so that it
    /// changes smoothly as the surface crosses a cell) [m²].
    fn areas<K: Kernel>(&self, spread: &Spread<K>, nb: &Neighbourhood) -> Vec<f64> {
        let map = &self.map;
        let air: Vec<f64> = self
            .edge
            .par_iter()
            .map(|&(k, _)| 1.0 - map.fraction_at(spread, nb, k as usize).clamp(0.0, 1.0))
            .collect();
        let mut area = vec![0.0; map.cavities];
        for (&(_, c), a) in self.edge.iter().zip(&air) {
            area[c as usize] += a;
        }
        let cell = map.cell_area();
        area.into_iter().map(|a| a * cell).collect()
    }

    fn set_areas(&mut self, area: Vec<f64>) {
        self.pressure = self
            .a0
            .iter()
            .zip(&area)
            .map(|(&a0, &a)| {
                if a0.is_nan() {
                    0.0
                } else {
                    self.params.pressure(a0, a)
                }
            })
            .collect();
        self.area = area;
    }

    /// The air's push on the water near a cavity with air, a_i += (2 p̄_i/ρ_i) G_i with
    /// G_i = Σ_j V_j ∇_i W_ij over fluid and walls. The sum of V_j ∇W over a full support
    /// vanishes, so G_i = −Σ_air V ∇W: the part of i's support that holds no particles, here
    /// filled with the air's pressure p̄_i (the kernel mean over the support's air cells, open
    /// air 0) in the symmetric pressure term of the momentum equation (paper eq. 7), the water
    /// at the interface carrying that pressure as its boundary condition: −Σ_air V (p̄ + p̄) ∇W/ρ_i.
    /// Below a flat surface, G integrates over depth to half the normal (half the kernel lies
    /// beyond the surface), so the water feels p̄ per unit area of interface, and the work the air
    /// does is p̄ dA, what [`EntrappedAir::stored_energy`] counts. Measured on the diving bell
    /// with soft air (p_atm = 20 kPa, γ = 1): the air's pressure is the hydrostatic pressure at
    /// its interface within 3%, and it compresses as Boyle says; with p̄ G_i instead of 2 p̄ G_i
    /// the interface frays, the two measures of the area part, and energy grows by 1.5%.
    fn push<K: Kernel>(&self, spread: &Spread<K>, nb: &Neighbourhood, acc: &mut [DVec2]) {
        let map = &self.map;
        let (f, w) = (spread.fluid, spread.walls);
        let (support2, reach) = (spread.support2, self.reach);
        let kernel = spread.kernel;
        acc.par_iter_mut().enumerate().for_each(|(i, a)| {
            let x = f.pos[i];
            let Some(k) = map.cell_of(x) else { return };
            if !self.near[k] {
                return;
            }
            let Some((is, js)) = map.cells_near(x, reach) else {
                return;
            };
            // Σ W and Σ p W over the air cells.
            let (mut air, mut pw) = (0.0, 0.0);
            for j in js {
                for c in is.clone() {
                    let cell = j * map.nx + c;
                    let l = map.labels[cell];
                    if l == WATER || l == SOLID {
                        continue;
                    }
                    let r2 = (map.centre(cell) - x).length_squared();
                    if r2 < support2 {
                        let wk = kernel.w(r2.sqrt());
                        air += wk;
                        if l != OPEN_AIR {
                            pw += self.pressure[l as usize] * wk;
                        }
                    }
                }
            }
            if pw == 0.0 {
                return;
            }
            let mut g = DVec2::ZERO;
            nb.for_each_fluid_near(x, |j| {
                let r = x - f.pos[j];
                let r2 = r.length_squared();
                if r2 < support2 && r2 > 0.0 {
                    g += f.mass / f.rho[j] * kernel.grad_factor(r2.sqrt()) * r;
                }
            });
            nb.for_each_wall_near(x, |j| {
                let r = x - w.pos[j];
                let r2 = r.length_squared();
                if r2 < support2 && r2 > 0.0 {
                    g += w.mass[j] / spread.rho0 * kernel.grad_factor(r2.sqrt()) * r;
                }
            });
            *a += 2.0 * (pw / air) / f.rho[i] * g;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn air() -> EntrappedAir {
        toml::from_str("").unwrap()
    }

    #[test]
    fn defaults_are_atmospheric_adiabatic_air() {
        let a = air();
        assert_eq!((a.p_atm, a.gamma, a.every), (101_325.0, 1.4, 10));
        assert!(a.validate().is_ok());
        // Squeezed to 95% of its area: p V^γ stays what it was at closing, and the gauge
        // pressure is γ · 5% of an atmosphere to first order (the second order adds (γ+1)/2 ·
        // 5% = 6% of that).
        let p = a.pressure(1.0, 0.95);
        assert!(((p + a.p_atm) * 0.95f64.powf(1.4) / a.p_atm - 1.0).abs() < 1e-12);
        assert!((p / (1.4 * 0.05 * a.p_atm) - 1.06).abs() < 0.01, "{p}");
        assert_eq!(a.pressure(0.3, 0.3), 0.0);
        let bad: EntrappedAir = toml::from_str("gamma = 2.5").unwrap();
        assert_eq!(bad.validate().unwrap_err().0, "gamma");
        // The stored energy is the integral of the pressure: check it by the midpoint rule.
        let n = 10_000;
        let integral: f64 = (0..n)
            .map(|k| a.pressure(1.0, 0.9 + 0.1 * (k as f64 + 0.5) / n as f64) * 0.1 / n as f64)
            .sum();
        assert!((a.stored_energy(1.0, 0.9) / integral - 1.0).abs() < 1e-6);
        let boyle: EntrappedAir = toml::from_str("gamma = 1.0").unwrap();
        let integral: f64 = (0..n)
            .map(|k| boyle.pressure(1.0, 0.5 + 0.5 * (k as f64 + 0.5) / n as f64) * 0.5 / n as f64)
            .sum();
        assert!((boyle.stored_energy(1.0, 0.5) / integral - 1.0).abs() < 1e-6);
        let never: EntrappedAir = toml::from_str("every = 0").unwrap();
        assert_eq!(never.validate().unwrap_err().0, "every");
    }
}
