//! Colours of the charts: the diverging ramp, its symmetric-log mapping and the
//! fixed palettes.

use super::*;

/// The diverging ramp (ColorBrewer RdBu, reversed): blue at -1, near-white at 0, red
/// at +1, at eleven evenly spaced stops.
pub(super) const RAMP: [(u8, u8, u8); 11] = [
    (5, 48, 97),
    (33, 102, 172),
    (67, 147, 195),
    (146, 197, 222),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (244, 165, 130),
    (214, 96, 77),
    (178, 24, 43),
    (103, 0, 31),
];

/// The colour of `t` in [-1, 1] on the diverging ramp (clamped; NaN maps to 0).
pub fn ramp(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(-1.0, 1.0) };
    let s = (t + 1.0) * 5.0; // 0..=10
    let i = (s.floor() as usize).min(9);
    let f = s - i as f64;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A colour scale centred on zero with a symmetric range [-range, range] (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diverging {
    /// Half-width of the range (1/s), > 0: the largest |value| mapped.
    pub range: f64,
    /// Linear or symmetric-log.
    pub scale: ColourScale,
}

impl Diverging {
    /// The scale whose range is the largest finite |value| (1 when there is none or it
    /// is zero), so that zero is the centre and the extreme value of either sign ends
    /// the ramp.
    pub fn fit(values: impl IntoIterator<Item = f64>, scale: ColourScale) -> Self {
        let m = values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        Diverging {
            range: if m > 0.0 { m } else { 1.0 },
            scale,
        }
    }

    /// The linear threshold of the symmetric-log scale (1/s).
    pub fn linthresh(&self) -> f64 {
        self.range * 10f64.powf(-SYMLOG_DECADES)
    }

    /// `v` (1/s) mapped to [-1, 1]: odd (`normalise(-v) = -normalise(v)`), 0 at 0,
    /// +-1 at +-range, monotone.
    pub fn normalise(&self, v: f64) -> f64 {
        let v = v.clamp(-self.range, self.range);
        match self.scale {
            ColourScale::Linear => v / self.range,
            ColourScale::Symlog => {
                let c = self.linthresh();
                v.signum() * (v.abs() / c).ln_1p() / (self.range / c).ln_1p()
            }
        }
    }

    /// The inverse of [`Diverging::normalise`]: the value (1/s) at `t` in [-1, 1].
    pub fn value_at(&self, t: f64) -> f64 {
        let t = t.clamp(-1.0, 1.0);
        match self.scale {
            ColourScale::Linear => t * self.range,
            ColourScale::Symlog => {
                let c = self.linthresh();
                t.signum() * c * ((t.abs() * (self.range / c).ln_1p()).exp() - 1.0)
            }
        }
    }

    /// The colour of `v` (1/s).
    pub fn colour(&self, v: f64) -> RGBColor {
        ramp(self.normalise(v))
    }

    /// Values (1/s) to label on the colour bar, ascending: 0, +-range, and for the
    /// symmetric-log scale the powers of ten between the threshold and the range; for
    /// the linear one the halves.
    pub fn ticks(&self) -> Vec<f64> {
        let r = self.range;
        let mut pos = vec![r];
        match self.scale {
            ColourScale::Linear => pos.push(r / 2.0),
            ColourScale::Symlog => {
                let lo = (self.linthresh() * 3.0).log10().ceil() as i32;
                let hi = r.log10().floor() as i32;
                for k in lo..=hi {
                    let p = 10f64.powi(k);
                    // Keep labels apart from the end label.
                    if self.normalise(p) < 0.93 {
                        pos.push(p);
                    }
                }
            }
        }
        let mut out: Vec<f64> = pos.iter().map(|p| -p).collect();
        out.push(0.0);
        out.extend(pos);
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_centred_and_diverging() {
        assert_eq!(ramp(0.0), RGBColor(247, 247, 247));
        assert_eq!(ramp(-1.0), RGBColor(5, 48, 97));
        assert_eq!(ramp(1.0), RGBColor(103, 0, 31));
        for k in 1..=20 {
            let t = k as f64 / 20.0;
            let (b, r) = (ramp(-t), ramp(t));
            assert!(b.2 > b.0, "negative side is blue at {t}: {b:?}");
            assert!(r.0 > r.2, "positive side is red at {t}: {r:?}");
        }
        // Darker (further from white) as |t| grows, on both sides.
        let dark = |c: RGBColor| 3 * 255 - (c.0 as i32 + c.1 as i32 + c.2 as i32);
        for k in 1..20 {
            let (t0, t1) = (k as f64 / 20.0, (k + 1) as f64 / 20.0);
            assert!(dark(ramp(t1)) >= dark(ramp(t0)));
            assert!(dark(ramp(-t1)) >= dark(ramp(-t0)));
        }
        assert_eq!(ramp(5.0), ramp(1.0));
        assert_eq!(ramp(f64::NAN), ramp(0.0));
    }

    #[test]
    fn diverging_scale_is_symmetric_about_zero() {
        for scale in [ColourScale::Linear, ColourScale::Symlog] {
            // Mostly positive data still gets a symmetric range.
            let d = Diverging::fit([-0.07, 0.01, 3.86, f64::NAN, 1.0], scale);
            assert_eq!(d.range, 3.86);
            assert_eq!(d.normalise(0.0), 0.0);
            assert_eq!(d.colour(0.0), ramp(0.0));
            assert!((d.normalise(3.86) - 1.0).abs() < 1e-12);
            assert!((d.normalise(-3.86) + 1.0).abs() < 1e-12);
            let mut last = -2.0;
            for k in -100..=100 {
                let v = 3.86 * k as f64 / 100.0;
                let t = d.normalise(v);
                assert!((t + d.normalise(-v)).abs() < 1e-12, "odd at {v}");
                assert!(t > last, "monotone at {v}");
                last = t;
                assert!((d.value_at(t) - v).abs() < 1e-9 * 3.86, "inverse at {v}");
            }
            let ticks = d.ticks();
            assert!(ticks.contains(&0.0) && ticks.contains(&3.86) && ticks.contains(&-3.86));
            for &v in &ticks {
                assert!(ticks.contains(&-v), "tick {v} mirrored");
            }
        }
        let s = Diverging::fit([-0.07, 3.86], ColourScale::Symlog);
        // The small stable margin stays visible: well away from the centre colour.
        assert!(s.normalise(-0.07) < -0.3);
        assert!(Diverging::fit([-0.07, 3.86], ColourScale::Linear).normalise(-0.07) > -0.05);
        assert_eq!(
            Diverging::fit([0.0, f64::NAN], ColourScale::Linear).range,
            1.0
        );
    }
}
