//! `sph adapters`: every adapter wgpu sees, and which one `--backend gpu` would take.

use anyhow::Result;

pub fn adapters() -> Result<()> {
    let opts = sph_wgpu::ContextOptions::from_env();
    let all = sph_wgpu::context::list_adapters(opts.backends);
    if all.is_empty() {
        // The same error `--backend gpu` gives, naming the package to install.
        sph_wgpu::create_headless_with(&opts)?;
    }
    for a in &all {
        crate::say!("{}", sph_wgpu::context::describe(a));
    }
    let chosen = sph_wgpu::create_headless_with(&opts)?;
    crate::say!("--backend gpu uses: {}", chosen.info.name);
    Ok(())
}
