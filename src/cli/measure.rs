//! `synth`, `compare`, `diagnose`, `fit`, `calibrate`: the model against measurements.
//! (Owned by the measurement workflow; placeholders until it lands.)

#[derive(clap::Args)]
pub struct SynthArgs {}
#[derive(clap::Args)]
pub struct CompareArgs {}
#[derive(clap::Args)]
pub struct DiagnoseArgs {}
#[derive(clap::Args)]
pub struct FitArgs {}
#[derive(clap::Args)]
pub struct CalibrateArgs {}

pub fn synth(_: SynthArgs) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
pub fn compare(_: CompareArgs) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
pub fn diagnose(_: DiagnoseArgs) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
pub fn fit(_: FitArgs) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
pub fn calibrate(_: CalibrateArgs) -> anyhow::Result<()> {
    anyhow::bail!("not implemented yet")
}
