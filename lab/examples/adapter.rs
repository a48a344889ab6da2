//! Prints the adapter the headless context picks (honouring `WGPU_BACKEND` and
//! `WGPU_ADAPTER_NAME`) and exits non-zero, naming the fix, when there is none.

fn main() {
    match sfumato_lab::context::HeadlessContext::new() {
        Ok(ctx) => {
            println!(
                "adapter: {} | backend {:?} | type {:?} | driver {} {} | timestamps: {} | \
                 read_write color: rgba16f {} rgba32f {}",
                ctx.info.name,
                ctx.info.backend,
                ctx.info.device_type,
                ctx.info.driver,
                ctx.info.driver_info,
                ctx.has_timestamps(),
                ctx.color_read_write(wgpu::TextureFormat::Rgba16Float),
                ctx.color_read_write(wgpu::TextureFormat::Rgba32Float)
            );
        }
        Err(e) => {
            eprintln!("adapter: {e}");
            std::process::exit(1);
        }
    }
}
