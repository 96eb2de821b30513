//! The queue's claim rules, on every backend: a server only claims points of its own solver
//! version, and a claim is the owner and its attempt, so a stale claim (reaped, then claimed
//! again by the same process) can neither renew nor complete the point.

use std::collections::BTreeMap;

use flapsweep::store::{NewPoint, NewSweep, ResultRecord, Store};
use serde_json::Value;

use crate::common::databases;

fn sweep(version: &str, hashes: &[&str]) -> NewSweep {
    NewSweep {
        name: "queue".into(),
        request_json: "{}".into(),
        base_json: "{}".into(),
        doe: "full_factorial".into(),
        seed: 0,
        solver_version: version.into(),
        priority: 0,
        tags: vec![],
        points: hashes
            .iter()
            .map(|h| NewPoint {
                hash: h.to_string(),
                params: BTreeMap::from([("frequency_hz".to_string(), Value::from(10.0))]),
                design_json: "{}".into(),
                warm_start: false,
            })
            .collect(),
        refining: false,
    }
}

fn result(version: &str) -> ResultRecord {
    ResultRecord {
        solver_version: version.into(),
        mean_thrust_gf: 12.5,
        vehicle_mass_g: 23.1,
        cycles: 4,
        steps: 1600,
        periodic: true,
        solve_s: 1.0,
        ..ResultRecord::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn claims_respect_versions_and_attempts() {
    for db in databases("claims").await {
        let store = Store::connect(&db.url).await.expect("store");
        store
            .create_sweep(&sweep("v1", &["a", "b"]))
            .await
            .expect("v1");
        store.create_sweep(&sweep("v2", &["c"])).await.expect("v2");
        // v2 sees only its own point.
        let claimed = store.claim("w", "v2", 10, 30.0).await.expect("claim");
        assert_eq!(claimed.len(), 1, "{}", db.name);
        assert_eq!(claimed[0].hash, "c");
        // A lease of zero seconds has run out by the next statement: reaped and requeued.
        let stale = store
            .claim("w", "v1", 1, 0.0)
            .await
            .expect("claim")
            .remove(0);
        assert_eq!(stale.attempts, 1);
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        assert_eq!(store.reap(3).await.expect("reap"), 1, "{}", db.name);
        let fresh = store
            .claim("w", "v1", 1, 30.0)
            .await
            .expect("claim")
            .remove(0);
        assert_eq!((fresh.point_id, fresh.attempts), (stale.point_id, 2));
        // The stale claim is refused; the result it carried is still kept, once.
        assert!(!store.heartbeat(&stale, "w", 30.0).await.expect("beat"));
        assert!(!store
            .complete(&stale, "w", &result("v1"))
            .await
            .expect("complete"));
        assert!(store.heartbeat(&fresh, "w", 30.0).await.expect("beat"));
        assert!(store
            .complete(&fresh, "w", &result("v1"))
            .await
            .expect("complete"));
        assert_eq!(store.result_rows(&fresh.hash).await.expect("rows"), 1);
        // A v1 result does not complete the v2 point with the same design.
        store
            .create_sweep(&sweep("v2", &[&fresh.hash]))
            .await
            .expect("v2 again");
        let v2 = store.claim("w", "v2", 10, 30.0).await.expect("claim");
        assert_eq!(v2.len(), 1, "the v2 copy of {} is still queued", fresh.hash);
        store.close().await;
    }
}
