//! A headless GPU context for tests, examples and benches.
//!
//! Library code never needs this: every node borrows the host's `&wgpu::Device` and
//! `&wgpu::Queue`. The context exists so that the crate's own tests, examples and measurement
//! harness can run without a window.

use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};

/// How to fix a missing adapter, printed in [`Error::NoAdapter`].
pub const NO_ADAPTER_HINT: &str = "install a Vulkan driver; on headless Linux run \
`apt-get install -y mesa-vulkan-drivers` (Mesa lavapipe, Vulkan on the CPU); \
check WGPU_BACKEND / WGPU_ADAPTER_NAME if they are set";

/// A device and queue created without a surface, with GPU validation errors collected.
pub struct HeadlessContext {
    /// The wgpu instance.
    pub instance: wgpu::Instance,
    /// The chosen adapter.
    pub adapter: wgpu::Adapter,
    /// The device (features where the adapter has them: timestamp queries,
    /// `TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES`).
    pub device: wgpu::Device,
    /// The device's queue.
    pub queue: wgpu::Queue,
    /// Adapter information (name, backend, device type).
    pub info: wgpu::AdapterInfo,
    errors: Arc<Mutex<Vec<String>>>,
}

impl HeadlessContext {
    /// Picks an adapter honouring `WGPU_BACKEND` (e.g. `vulkan`; default: Vulkan, Metal or DX12)
    /// and `WGPU_ADAPTER_NAME`
    /// (case-insensitive substring), preferring discrete over integrated over CPU adapters, and
    /// creates a device with `TIMESTAMP_QUERY` (and the in-pass/in-encoder variants) where the
    /// adapter has them.
    ///
    /// # Errors
    /// [`Error::NoAdapter`] when nothing matches (the message names the fix),
    /// [`Error::RequestDevice`] when the device cannot be created.
    pub fn new() -> Result<Self> {
        quiet_wsi();
        // Default: the primary native backends (Vulkan, Metal, DX12); GL only when asked for.
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let name_filter = std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .map(|s| s.to_lowercase())
            .filter(|s| !s.is_empty());
        let adapters = pollster_block_on(instance.enumerate_adapters(backends));
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Other => 3,
            wgpu::DeviceType::Cpu => 4,
        };
        let adapter = adapters
            .into_iter()
            .filter(|a| {
                let info = a.get_info();
                name_filter
                    .as_ref()
                    .is_none_or(|f| info.name.to_lowercase().contains(f))
            })
            .min_by_key(|a| rank(a.get_info().device_type))
            .ok_or_else(|| {
                let mut filter = String::new();
                if let Ok(b) = std::env::var("WGPU_BACKEND") {
                    filter.push_str(&format!(" for WGPU_BACKEND={b}"));
                }
                if let Some(n) = &name_filter {
                    filter.push_str(&format!(" matching WGPU_ADAPTER_NAME={n}"));
                }
                Error::NoAdapter {
                    filter,
                    hint: NO_ADAPTER_HINT,
                }
            })?;
        let info = adapter.get_info();
        let wanted = wgpu::Features::TIMESTAMP_QUERY
            | wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES
            | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
            | wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES;
        let features = adapter.features() & wanted;
        let limits = adapter.limits();
        let (device, queue) = pollster_block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sfumato headless"),
            required_features: features,
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            info,
            errors,
        })
    }

    /// Whether `format` can be bound `read_write` on this device
    /// ([`sfumato::node::color_read_write_supported`]).
    pub fn color_read_write(&self, format: wgpu::TextureFormat) -> bool {
        sfumato::node::color_read_write_supported(&self.adapter, &self.device, format)
    }

    /// Whether `Rg11b10Ufloat` textures can be storage-written on this device
    /// ([`sfumato::node::storage_write_supported`]; pass it to
    /// [`sfumato::node::FrameTargets::with_rg11b10_storage`]).
    pub fn rg11b10_storage(&self) -> bool {
        sfumato::node::storage_write_supported(
            &self.adapter,
            &self.device,
            wgpu::TextureFormat::Rg11b10Ufloat,
        )
    }

    /// Whether GPU timestamps are available on this device.
    pub fn has_timestamps(&self) -> bool {
        self.device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// One line naming the adapter and backend, e.g. `NVIDIA H100 80GB HBM3 (Vulkan)`.
    pub fn adapter_line(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// Waits for all submitted work, then returns every validation / out-of-memory error the
    /// device reported since the last call as [`Error::Gpu`].
    ///
    /// # Errors
    /// [`Error::Gpu`] listing the errors, [`Error::Readback`] if polling fails.
    pub fn check_errors(&self) -> Result<()> {
        self.wait()?;
        let errs: Vec<String> = match self.errors.lock() {
            Ok(mut v) => std::mem::take(&mut *v),
            Err(_) => vec!["error sink poisoned".into()],
        };
        if errs.is_empty() {
            Ok(())
        } else {
            Err(Error::Gpu(errs.join("\n")))
        }
    }

    /// Blocks until the queue is idle.
    ///
    /// # Errors
    /// [`Error::Readback`] if the device is lost or polling times out.
    pub fn wait(&self) -> Result<()> {
        wait_idle(&self.device)
    }
}

/// Gives Mesa's window-system code the `XDG_RUNTIME_DIR` it looks for, where the environment
/// has none (CI, containers): a private folder under the temp dir. Without it every device
/// creation prints `XDG_RUNTIME_DIR is invalid or not set` although nothing here has a window.
pub fn quiet_wsi() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
            return;
        }
        let dir = std::env::temp_dir().join("sfumato-xdg-runtime");
        if std::fs::create_dir_all(&dir).is_ok() {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            }
            // Set once, before this process creates any device (the first context).
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    });
}

/// Blocks until all work submitted to `device` has finished.
///
/// # Errors
/// [`Error::Readback`] if the device poll fails.
pub fn wait_idle(device: &wgpu::Device) -> Result<()> {
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map(|_| ())
        .map_err(|e| Error::Readback(e.to_string()))
}

/// Minimal blocking executor for wgpu's futures (they complete after a device poll or at once on
/// native backends).
pub(crate) fn pollster_block_on<F: std::future::Future>(fut: F) -> F::Output {
    use std::task::{Context, Poll, RawWaker, RawWakerVTable, Waker};
    fn clone(_: *const ()) -> RawWaker {
        RawWaker::new(std::ptr::null(), &VTABLE)
    }
    fn noop(_: *const ()) {}
    static VTABLE: RawWakerVTable = RawWakerVTable::new(clone, noop, noop, noop);
    // SAFETY: the vtable's functions ignore the data pointer, so a null pointer is fine.
    let waker = unsafe { Waker::from_raw(RawWaker::new(std::ptr::null(), &VTABLE)) };
    let mut cx = Context::from_waker(&waker);
    let mut fut = std::pin::pin!(fut);
    loop {
        if let Poll::Ready(v) = fut.as_mut().poll(&mut cx) {
            return v;
        }
        std::thread::yield_now();
    }
}
