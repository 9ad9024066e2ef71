//! Stepping the exponential integrator: pairs of steps under step doubling, the
//! contact search and the approach of events on each accepted step.

use super::basis::NODES;
use super::colloc::{advance_surface, Free, Lu, Mech, Solved, StepFailure, StepInput, MECH};
use super::dense::{state_at, z_at_time};
use super::level::{Level, Rule};
use super::run::{
    level_below, level_length, Cached, Expo, ExpoError, ExpoOptions, ExpoStats, Last, StepEnd,
    APPROACH, HANDOVER_LEVEL, MIN_LEVEL, RICHARDSON,
};
use super::split::{Search, Speed};
use crate::charmat::C64;
use crate::system::Phase;

impl Expo {
    /// Solves one step of level `k` from the mechanics `m0` and the modal surface `c0`,
    /// writing the surface at its end into `c1`; `prev` is the previous step's nodes for
    /// the Newton start.
    #[allow(clippy::too_many_arguments)] // the step's inputs; one call site per use
    fn solve_step(
        &mut self,
        mech: &Mech,
        h: f64,
        m0: &[f64; MECH],
        c0: &[C64],
        c1: &mut [C64],
        prev: Option<&([[f64; MECH]; NODES], f64)>,
    ) -> Result<Solved, StepFailure> {
        let basis = self.modal.of(self.phase);
        let entry = match self.cache.entry((self.phase, h.to_bits())) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                self.stats.levels_built += 1;
                e.insert(Cached {
                    level: Level::new(&self.rule, basis, h),
                    lu: None,
                })
            }
        };
        let free = Free::new(&entry.level, c0);
        let mut ntol = [0.0; MECH];
        for c in 0..MECH {
            // 1e-3 of the error tolerance, but not below the map's rounding.
            let floor = 1e-14 * (self.mech_scale[c] + m0[c].abs());
            ntol[c] = (1e-3 * tolerance(&self.opts, &self.mech_scale, c, m0[c].abs())).max(floor);
        }
        let input = StepInput {
            rule: &self.rule,
            level: &entry.level,
            mech,
            m0,
            free: &free,
            tol: &ntol,
        };
        let mut nodes = predict(&self.rule, m0, prev, h);
        let solved = solve(&input, &mut entry.lu, &mut nodes, &mut self.stats)?;
        c1.copy_from_slice(c0);
        advance_surface(&entry.level, &solved.data, c1);
        Ok(solved)
    }

    /// The split form of the solved step `s` from `m0` and `c0`: its contact function
    /// into `self.contact`, and its bit speed.
    fn split_step(
        &mut self,
        mech: &Mech,
        h: f64,
        m0: &[f64; MECH],
        c0: &[C64],
        s: &Solved,
    ) -> Speed {
        let sign = if self.phase == Phase::Interrupted {
            -1.0
        } else {
            1.0
        };
        let level = &self.cache[&(self.phase, h.to_bits())].level;
        self.contact
            .set_contact(&self.rule, &level.split, h, m0[0], c0, &s.data, sign);
        // The speed reads the contact function's `a1` part; while interrupted the speed
        // has no surface term (`beta = 0`), so the sign does not matter.
        Speed::new(
            &self.rule,
            h,
            self.omega0,
            m0[0],
            m0[3],
            mech.beta[3],
            &s.data,
            &self.contact,
        )
    }

    /// One accepted step toward `t_end` (s), with as many rejected attempts as it takes.
    ///
    /// The error is estimated by step doubling: a step of `2h` and two of `h` from the
    /// same start, `err = |y_2h - y_h,h| / 15` in the norm of `simulate` (local order 5
    /// at least; measured 5 to 7). The two steps of `h` are taken, one per call: the
    /// second is kept and taken at the next call, unless an event or the horizon ends
    /// the first.
    pub fn step(&mut self, t_end: f64) -> Result<StepEnd, ExpoError> {
        let mech = self.mech.ok_or(ExpoError::NoTransport { phase: "none" })?;
        if let Some((h, solved, ready)) = self.pending.take() {
            let m0 = self.m;
            if ready {
                std::mem::swap(&mut self.contact, &mut self.contact2);
                std::mem::swap(&mut self.speed, &mut self.speed2);
            }
            return self.commit(&mech, (h, m0, solved), t_end, ready);
        }
        if self.omega0 + self.m[3] < self.opts.min_speed {
            return Ok(StepEnd::Slow);
        }
        let mut bufs = Bufs {
            start: std::mem::take(&mut self.c),
            half: std::mem::take(&mut self.c_half),
            big: std::mem::take(&mut self.c_big),
            two: std::mem::take(&mut self.c_two),
        };
        let result = self.accept_pair(&mech, &mut bufs);
        self.c = bufs.start;
        self.c_half = bufs.half;
        self.c_big = bufs.big;
        self.c_two = bufs.two;
        match result? {
            None => Ok(StepEnd::Slow),
            Some((h, first, second, ready)) => {
                self.pending = second.map(|s| (h, s, ready));
                let m0 = self.m;
                let end = self.commit(&mech, (h, m0, first), t_end, ready);
                if !matches!(end, Ok(StepEnd::Full)) {
                    self.pending = None;
                }
                end
            }
        }
    }

    /// Attempts pairs from the current state until one passes the error test and keeps
    /// the bit turning; `None` when the angle clock should hand over.
    fn accept_pair(&mut self, mech: &Mech, bufs: &mut Bufs) -> Result<Option<Accepted>, ExpoError> {
        let opts = self.opts;
        let k_max = level_below(opts.max_sectors);
        let mut attempts = 0u64;
        loop {
            attempts += 1;
            if attempts > opts.max_steps {
                return Err(ExpoError::MaxSteps {
                    t: self.m[4],
                    steps: opts.max_steps,
                });
            }
            if self.k < HANDOVER_LEVEL && opts.min_speed > 0.0 {
                // Steps this short mean the mechanics outrun the angle clock (the bit
                // slowing into a stick, or a low Omega0): the time clock is the better
                // one here.
                return Ok(None);
            }
            if self.k < MIN_LEVEL {
                return Err(ExpoError::StepTooSmall { t: self.m[4] });
            }
            let (h, big) = match opts.fixed_sectors {
                Some(h) => (h, None),
                None => (level_length(self.k - 4), Some(level_length(self.k))),
            };
            let Ok((first, second, err)) = self.try_pair(mech, h, big, bufs) else {
                self.stats.rejected += 1;
                self.prev = None;
                self.k -= 4;
                continue;
            };
            if !(err <= 1.0) {
                self.stats.rejected += 1;
                let fac = if err.is_finite() {
                    0.9 * err.powf(-1.0 / 5.0)
                } else {
                    0.2
                };
                self.k = (self.k - 1).min(self.k + level_below(fac.max(0.2)));
                continue;
            }
            // Both halves must keep the bit turning (proved on their dense output).
            let ready = opts.min_speed > 0.0;
            if ready && !self.floors_hold(mech, h, &first, second.as_ref(), bufs) {
                self.stats.rejected += 1;
                if h < 1.0 / 64.0 {
                    return Ok(None);
                }
                self.k -= 4;
                continue;
            }
            if big.is_some() {
                let fac = (0.9 * err.max(1e-12).powf(-1.0 / 5.0)).min(2.0);
                self.k = (self.k + level_below(fac)).min(k_max);
            }
            return Ok(Some((h, first, second, ready)));
        }
    }

    /// The step of `h` from the current state and, with `big = Some(2h)`, the step of
    /// `2h` and the second step of `h`; the estimate `err` (0 for fixed steps).
    fn try_pair(
        &mut self,
        mech: &Mech,
        h: f64,
        big: Option<f64>,
        bufs: &mut Bufs,
    ) -> Result<(Solved, Option<Solved>, f64), StepFailure> {
        let m = self.m;
        let prev = self.prev;
        let first = self.solve_step(mech, h, &m, &bufs.start, &mut bufs.half, prev.as_ref())?;
        let Some(hb) = big else {
            return Ok((first, None, 0.0));
        };
        let b = self.solve_step(mech, hb, &m, &bufs.start, &mut bufs.big, prev.as_ref())?;
        let m1 = first.nodes[NODES - 1];
        let p1 = (first.nodes, h);
        let s = self.solve_step(mech, h, &m1, &bufs.half, &mut bufs.two, Some(&p1))?;
        let (eb, e2) = (b.nodes[NODES - 1], s.nodes[NODES - 1]);
        let mut em = 0.0;
        for c in 0..MECH {
            let tol = tolerance(&self.opts, &self.mech_scale, c, m[c].abs().max(e2[c].abs()));
            em += ((eb[c] - e2[c]) / tol).powi(2);
        }
        // RMS of the physical surface difference <= ||dc||_2 (unit columns).
        let dc: f64 = bufs
            .big
            .iter()
            .zip(&bufs.two)
            .map(|(a, b)| (a - b).norm_sqr())
            .sum();
        let err = (em / MECH as f64).sqrt().max(dc.sqrt() / self.surface_tol) / RICHARDSON;
        Ok((first, Some(s), err))
    }

    /// Whether both steps of a pair prove the bit speed above half the floor; their
    /// split forms are left in `contact`, `speed` and `contact2`, `speed2`.
    fn floors_hold(
        &mut self,
        mech: &Mech,
        h: f64,
        first: &Solved,
        second: Option<&Solved>,
        bufs: &Bufs,
    ) -> bool {
        let m = self.m;
        self.speed = self.split_step(mech, h, &m, &bufs.start, first);
        let mut floor = self.speed.floor();
        if let Some(s) = second {
            let m1 = first.nodes[NODES - 1];
            std::mem::swap(&mut self.contact, &mut self.contact2);
            self.speed2 = self.split_step(mech, h, &m1, &bufs.half, s);
            floor = floor.min(self.speed2.floor());
            std::mem::swap(&mut self.contact, &mut self.contact2);
        }
        floor >= 0.5 * self.opts.min_speed
    }

    /// Takes the solved step `(h, m, s)` from the current state: the contact search on
    /// its dense output, the horizon, and the new state. With `ready` the step's split
    /// form is already in `self.contact` and `self.speed`.
    fn commit(
        &mut self,
        mech: &Mech,
        (h, m, s): (f64, [f64; MECH], Solved),
        t_end: f64,
        ready: bool,
    ) -> Result<StepEnd, ExpoError> {
        let speed = if ready {
            self.speed
        } else {
            let c = std::mem::take(&mut self.c);
            let speed = self.split_step(mech, h, &m, &c, &s);
            self.c = c;
            speed
        };
        let Some((z_end, result)) = self.locate(h, &m, &s, t_end) else {
            // Not decided within the budget: shorter steps from here.
            self.stats.rejected += 1;
            self.pending = None;
            self.prev = None;
            self.k -= 8;
            return self.step(t_end);
        };
        self.stats.accepted += 1;
        self.just_fired = false;
        // The dense output inside a step is of lower accuracy than the step's end, so
        // an event or the horizon far inside it is approached by shorter steps (ends
        // all) until the rest is below APPROACH sectors.
        if z_end < 1.0 && z_end * h > APPROACH {
            if let Some(end) = self.approach(mech, m, z_end * h, t_end) {
                return end;
            }
        }
        self.c0.copy_from_slice(&self.c);
        if z_end < 1.0 {
            let basis = self.modal.of(self.phase);
            let mut mz = m;
            state_at(
                &self.rule,
                basis,
                mech,
                h,
                &m,
                &self.c0,
                &s.data,
                z_end,
                &mut mz,
                &mut self.c,
                &mut self.ints,
            );
            self.stats.dense_evals += 1;
            self.m = mz;
            if result == StepEnd::Horizon {
                self.m[4] = t_end;
            }
            self.prev = None;
        } else {
            advance_surface(
                &self.cache[&(self.phase, h.to_bits())].level,
                &s.data,
                &mut self.c,
            );
            self.m = s.nodes[NODES - 1];
            self.prev = Some((s.nodes, h));
        }
        self.last = Some(Last {
            h,
            m0: m,
            speed,
            data: s.data,
            z_end,
        });
        Ok(result)
    }

    /// Where the step ends: the first contact crossing on its dense output, or the
    /// horizon, or its end (`z = 1`); `None` when the search was not decided.
    fn locate(
        &mut self,
        h: f64,
        m: &[f64; MECH],
        s: &Solved,
        t_end: f64,
    ) -> Option<(f64, StepEnd)> {
        let mut z_end = 1.0;
        let mut result = StepEnd::Full;
        if self.just_fired || !(self.contact.margin() > 0.0) {
            self.stats.searched_steps += 1;
            match self.contact.first_negative(1e-14, self.just_fired) {
                Search::Clear => {}
                Search::Crossing(_, b) => {
                    z_end = b;
                    result = StepEnd::Contact;
                }
                Search::Undecided => return None,
            }
        }
        let t_at = if z_end < 1.0 {
            super::dense::time_at(&self.rule, h, m[4], &s.data, z_end)
        } else {
            s.nodes[NODES - 1][4]
        };
        if t_at >= t_end {
            z_end = z_at_time(&self.rule, h, m[4], &s.data, t_end);
            result = StepEnd::Horizon;
        }
        Some((z_end, result))
    }

    /// A whole-level step from `m` ending before `target` sectors (an event's or the
    /// horizon's place), taken instead; `None` if it could not be solved.
    fn approach(
        &mut self,
        mech: &Mech,
        m: [f64; MECH],
        target: f64,
        t_end: f64,
    ) -> Option<Result<StepEnd, ExpoError>> {
        let h2 = level_length(level_below(0.9 * target));
        let mut c2 = std::mem::take(&mut self.c_half);
        let c1 = std::mem::take(&mut self.c);
        let prev = self.prev;
        let shorter = self.solve_step(mech, h2, &m, &c1, &mut c2, prev.as_ref());
        self.c = c1;
        self.c_half = c2;
        let s2 = shorter.ok()?;
        self.stats.approach_steps += 1;
        self.pending = None;
        let end = self.commit(mech, (h2, m, s2), t_end, false);
        // The next pair's first step reaches just past the rest.
        self.k = self.k.min(level_below(target - h2) + 5);
        Some(end)
    }
}

/// The surface buffers of a pair attempt: the start, after the first step of `h`,
/// after the step of `2h`, after the second step of `h`.
struct Bufs {
    start: Vec<C64>,
    half: Vec<C64>,
    big: Vec<C64>,
    two: Vec<C64>,
}

/// An accepted pair: `h`, its first and second step, and whether their contact
/// functions are ready.
type Accepted = (f64, Solved, Option<Solved>, bool);

/// The error tolerance of mechanics component `c` of size `size`: `atol scale + rtol
/// size`, except for the time, whose tolerance is absolute (`(atol + rtol) tau0`): every
/// event time inherits its error, and `rtol t` would grow with the run.
fn tolerance(opts: &ExpoOptions, scale: &[f64; MECH], c: usize, size: f64) -> f64 {
    if c == 4 {
        (opts.atol + opts.rtol) * scale[4]
    } else {
        opts.atol * scale[c] + opts.rtol * size
    }
}

/// The start of the Newton iteration: the previous step's node polynomial extrapolated,
/// or the constant start.
fn predict(
    rule: &Rule,
    m0: &[f64; MECH],
    prev: Option<&([[f64; MECH]; NODES], f64)>,
    h: f64,
) -> [[f64; MECH]; NODES] {
    let mut nodes = [*m0; NODES];
    if let Some((pn, ph)) = prev {
        let mut l = [0.0; NODES];
        for (j, node) in nodes.iter_mut().enumerate().skip(1) {
            let z = 1.0 + rule.five.points[j] * h / ph;
            rule.five.values(z, &mut l);
            for c in 0..MECH {
                node[c] = (0..NODES).map(|i| l[i] * pn[i][c]).sum();
            }
        }
    }
    nodes
}

/// Newton with the cached matrix, formed anew at the current iterate whenever it
/// contracts too slowly (at most [`REFRESHES`] times).
fn solve(
    input: &StepInput<'_>,
    lu: &mut Option<Lu>,
    nodes: &mut [[f64; MECH]; NODES],
    stats: &mut ExpoStats,
) -> Result<super::colloc::Solved, StepFailure> {
    let mut its = 0u32;
    let mut result = Err(StepFailure::Slow);
    for round in 0..=REFRESHES {
        if lu.is_none() || round > 0 {
            *lu = Some(input.jacobian(nodes)?);
            stats.jacobians += 1;
        }
        result = input.newton(nodes, lu.as_ref().expect("set above"), &mut its);
        if result != Err(StepFailure::Slow) {
            break;
        }
    }
    stats.newton_iterations += its as u64;
    result?;
    input.finish(*nodes)
}

/// Newton matrices formed anew per step at most.
const REFRESHES: usize = 3;
