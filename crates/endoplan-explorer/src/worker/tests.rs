use super::*;
use crate::fields::Fields;
use endoplan_core::session::NoRecording;
use rerun::external::re_viewer::external::re_log_channel::{LogReceiver, SmartMessagePayload};
use std::sync::atomic::AtomicUsize;

/// Reads the channel as the viewer would (answering flushes); counts the log messages.
fn drain(rx: LogReceiver) -> Arc<AtomicUsize> {
    let count = Arc::new(AtomicUsize::new(0));
    let c = count.clone();
    std::thread::spawn(move || {
        while let Ok(msg) = rx.recv() {
            match msg.payload {
                SmartMessagePayload::Flush { on_flush_done } => on_flush_done(),
                SmartMessagePayload::Msg(_) => {
                    c.fetch_add(1, Ordering::SeqCst);
                }
                _ => {}
            }
        }
    });
    count
}

fn plan_of(fields: &Fields) -> (Plan, Arc<AtomicUsize>) {
    let c = fields.check().expect("valid fields");
    let (tx, rx) = crate::sink::channel();
    let count = drain(rx);
    let spec =
        PlanSpec { request: c.request, record_every: c.record_every, name: c.name, pick_plane: true, reference: None };
    (Plan::start(spec, tx, egui::Context::default()), count)
}

fn wait(plan: &Plan, mut until: impl FnMut(&Plan) -> bool) {
    let start = Instant::now();
    while !until(plan) {
        assert!(start.elapsed() < Duration::from_secs(300), "the plan did not get there: {:?}", plan.shared.lock());
        std::thread::sleep(Duration::from_millis(5));
    }
}

struct Direct(Request);

impl Visit for Direct {
    type Output = Vec<(String, &'static str, usize, f64, usize)>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
    {
        let config = self.0.validate_for(sys).expect("valid");
        let runs = session::run(&config, &mut NoRecording).runs;
        runs.iter()
            .map(|r| (r.spec.name.clone(), status_word(r.status), r.iterations, r.error_norm, r.crossings.len()))
            .collect()
    }
}

#[test]
fn a_plan_fills_the_table_with_the_sessions_numbers_and_streams_a_recording() {
    let fields = Fields::default();
    let (mut plan, count) = plan_of(&fields);
    wait(&plan, Plan::is_finished);
    plan.reap();
    let s = plan.shared.lock();
    assert_eq!(s.error, None);
    assert!(s.store_id.is_some() && count.load(Ordering::SeqCst) > 10, "{} messages", count.load(Ordering::SeqCst));
    let shown: Vec<_> =
        s.rows.iter().map(|r| (r.run.clone(), r.status.as_str(), r.iteration, r.error_norm, r.crossings)).collect();
    let want = presentation::with_system(fields.system, Direct(fields.check().expect("valid").request));
    assert_eq!(shown, want);
}

#[test]
fn cancel_stops_the_run_after_the_iteration_in_progress() {
    let mut fields = Fields::default();
    fields.target[0] = "3".into();
    fields.target[1] = "-2".into();
    let (mut plan, _) = plan_of(&fields);
    wait(&plan, |p| p.shared.lock().rows.first().is_some_and(|r| r.iteration >= 5));
    plan.cancel();
    let seen = plan.rows_at_cancel.clone().expect("the table at the cancel");
    wait(&plan, Plan::is_finished);
    let rows = plan.shared.lock().rows.clone();
    assert_eq!((rows[0].status.as_str(), rows[1].status.as_str()), ("stopped", "stopped"), "{rows:?}");
    assert!(rows[0].iteration <= seen[0].iteration + 1, "{rows:?} after the flag at {:?}", seen[0]);
    assert_eq!(rows[1].iteration, 0);
}
