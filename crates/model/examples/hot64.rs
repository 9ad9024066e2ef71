use drillsweep_model::stability::*;
use drillsweep_model::*;
fn main() {
    let m = Model::with_modes(Params::default(), 64).unwrap();
    let mut ws = Workspace::new(64);
    let o = StabilityOptions::default();
    for _ in 0..2000 { std::hint::black_box(ws.analyze(&m, &o)); }
}
