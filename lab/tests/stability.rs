//! Runs every registered stiff/extreme case (the same list the `stability` example reports).

use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::stability::{cases, CaseStatus};

#[test]
fn every_stability_case_passes() {
    let ctx = HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut failures = Vec::new();
    let all = cases();
    assert!(all.len() >= 9, "cases went missing: {}", all.len());
    for c in all {
        let out = (c.run)(&ctx);
        match out {
            Ok(o) => {
                println!("{}/{}: {:?}", c.effect, c.name, o);
                if let CaseStatus::Fail(why) = &o.status {
                    failures.push(format!("{}/{}: {why}", c.effect, c.name));
                }
                assert_eq!(o.nan_count + o.inf_count, 0, "{}/{}", c.effect, c.name);
            }
            Err(e) => failures.push(format!("{}/{}: error {e}", c.effect, c.name)),
        }
    }
    assert!(
        failures.is_empty(),
        "failing cases:\n{}",
        failures.join("\n")
    );
}
