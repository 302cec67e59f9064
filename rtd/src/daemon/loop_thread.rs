//! The loop thread's life: prefault its stack → (told) pin and SCHED_FIFO → (told) run → send
//! the outcome. Main drives it through channels so the start-up order stays exact and every
//! step's result is reported from main.

use super::port::Port;
use crate::io::Backend;
use crate::looping::{Law, Monotonic, Observer, Outcome, RtLoop, Shared};
use crate::rt::{self, SetupError};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

/// Stack of the loop thread and how much of it is prefaulted.
pub const STACK_BYTES: usize = 2 << 20;
pub const PREFAULT_STACK_BYTES: usize = 512 << 10;

pub(crate) enum Order {
    /// Pin (if Some) and set SCHED_FIFO (if Some).
    Setup {
        cpu: Option<usize>,
        priority: Option<i32>,
    },
    Run(Port),
    Abort,
}

pub(crate) struct SetupResult {
    pub pin: Option<Result<(), SetupError>>,
    pub fifo: Option<Result<(), SetupError>>,
}

pub(crate) enum Report {
    StackPrefaulted { tid: i32 },
    Setup(SetupResult),
    Done(Outcome),
}

pub(crate) struct LoopThread {
    pub orders: Sender<Order>,
    pub reports: Receiver<Report>,
    pub handle: JoinHandle<()>,
}

/// Spawns the loop thread; it prefaults its stack at once and then waits for orders.
pub(crate) fn spawn<B, L, O>(
    mut lp: RtLoop,
    mut io: B,
    mut law: L,
    shared: Arc<Shared>,
    mut obs: O,
) -> std::io::Result<LoopThread>
where
    B: Backend + 'static,
    L: Law + 'static,
    O: Observer + Send + 'static,
{
    let (orders, order_rx) = channel::<Order>();
    let (report_tx, reports) = channel::<Report>();
    let handle = std::thread::Builder::new()
        .name("rtd-loop".into())
        .stack_size(STACK_BYTES)
        .spawn(move || {
            crate::signals::block_in_this_thread();
            rt::prefault_stack::<PREFAULT_STACK_BYTES>();
            let tid = rt::gettid();
            shared.set_tid(tid);
            let _ = report_tx.send(Report::StackPrefaulted { tid });
            loop {
                match order_rx.recv() {
                    Ok(Order::Setup { cpu, priority }) => {
                        let pin = cpu.map(rt::pin_to_cpu);
                        let fifo = priority.map(rt::set_fifo);
                        let _ = report_tx.send(Report::Setup(SetupResult { pin, fifo }));
                    }
                    Ok(Order::Run(mut port)) => {
                        let out = lp.run(
                            &mut Monotonic,
                            &mut io,
                            &mut law,
                            &mut port,
                            &shared,
                            &mut obs,
                        );
                        let _ = report_tx.send(Report::Done(out));
                        return;
                    }
                    Ok(Order::Abort) | Err(_) => return,
                }
            }
        })?;
    Ok(LoopThread {
        orders,
        reports,
        handle,
    })
}
