//! NMT rules (CiA 301 §7.2.8, §7.3.2): boot-up and heartbeats, PDOs only in OPERATIONAL, SDO in
//! PRE-OPERATIONAL, nothing but NMT and heartbeats in STOPPED, and what the resets restore.

use super::*;
use redres_canopen::nmt::NmtCommand;
use redres_canopen::CanFrame;

#[tokio::test(start_paused = true)]
async fn cia301_boot_up_then_heartbeats_and_reset_node_restores_0x1017() {
    let s = start();
    s.m.sdo_write(2, 0x1017, 0, &20u16.to_le_bytes())
        .await
        .unwrap();
    wait(101).await;
    let hb: Vec<_> = s
        .bus
        .log()
        .into_iter()
        .filter(|l| l.frame.id() == 0x702)
        .collect();
    // Boot-up, then one heartbeat (pre-operational 0x7F) every 20 ms.
    assert_eq!(hb[0].frame.data(), [0x00]);
    assert!(hb.len() >= 6, "{}", hb.len());
    assert!(hb[1..].iter().all(|l| l.frame.data() == [0x7F]));
    for w in hb[1..].windows(2) {
        assert_eq!(w[1].at - w[0].at, Duration::from_millis(20));
    }
    s.m.nmt(NmtCommand::Start, 2).await.unwrap();
    wait(25).await;
    let last = s
        .bus
        .log()
        .into_iter()
        .rev()
        .find(|l| l.frame.id() == 0x702);
    assert_eq!(last.unwrap().frame.data(), [0x05]);
    // Reset node: boot-up again, producer back to its EDS default 0 (disabled).
    s.m.nmt(NmtCommand::ResetNode, 0).await.unwrap();
    let before = s.bus.log().len();
    wait(60).await;
    let after: Vec<_> = s.bus.log()[before..]
        .iter()
        .filter(|l| l.frame.id() == 0x702)
        .map(|l| l.frame.data().to_vec())
        .collect();
    assert_eq!(after, vec![vec![0x00]]);
}

#[tokio::test(start_paused = true)]
async fn cia301_pdos_are_processed_only_in_operational_and_sdo_works_in_pre_operational() {
    let s = start();
    wait(2).await;
    // TPDO3 synchronous with the statusword; RPDO1 (factory: 0x201, controlword, type 255).
    let cfg = pdo(
        PdoKind::Tpdo,
        3,
        0x381,
        1,
        vec![PdoEntry::new(0x6041, 0, 16)],
    );
    s.m.configure_pdo(1, &cfg).await.unwrap(); // SDO in PRE-OPERATIONAL
    let shutdown = CanFrame::new(0x201, &6u16.to_le_bytes()).unwrap();
    let count_tpdo = || s.bus.log().iter().filter(|l| l.frame.id() == 0x381).count();
    // PRE-OPERATIONAL: the RPDO is ignored and a SYNC produces no TPDO.
    s.m.send(shutdown).await.unwrap();
    s.m.sync().await.unwrap();
    wait(3).await;
    assert_eq!(s.m.drive_state(1).await.unwrap(), State::SwitchOnDisabled);
    assert_eq!(count_tpdo(), 0);
    // OPERATIONAL: both work.
    s.m.nmt(NmtCommand::Start, 1).await.unwrap();
    s.m.send(shutdown).await.unwrap();
    s.m.sync().await.unwrap();
    wait(3).await;
    assert_eq!(s.m.drive_state(1).await.unwrap(), State::ReadyToSwitchOn);
    assert_eq!(count_tpdo(), 1);
    // STOPPED: no PDOs and no SDO answers.
    s.m.nmt(NmtCommand::Stop, 1).await.unwrap();
    s.m.sync().await.unwrap();
    wait(3).await;
    assert_eq!(count_tpdo(), 1);
    let e = s.m.sdo_read(1, 0x6041, 0).await.unwrap_err();
    assert!(matches!(e, Error::Timeout(_)), "{e:?}");
}

#[tokio::test(start_paused = true)]
async fn reset_communication_restores_pdos_and_reset_node_keeps_the_stored_encoder_setting() {
    let s = start_commissioned();
    wait(2).await;
    s.m.sdo_write(1, 0x1800, 1, &0xC000_0181u32.to_le_bytes())
        .await
        .unwrap();
    s.m.sdo_write(1, 0x6081, 0, &500u32.to_le_bytes())
        .await
        .unwrap();
    s.m.nmt(NmtCommand::ResetCommunication, 1).await.unwrap();
    wait(5).await;
    // Communication objects back to the EDS defaults; application objects untouched.
    assert_eq!(
        s.m.sdo_read(1, 0x1800, 1).await.unwrap(),
        0x4000_0181u32.to_le_bytes()
    );
    assert_eq!(s.m.read_i32(1, 0x6081, 0).await.unwrap(), 500);
    // Reset node: application objects to defaults, the commissioned 0x2210:01 stays.
    s.m.sdo_write(1, 0x2210, 1, &2000u32.to_le_bytes())
        .await
        .unwrap();
    s.m.nmt(NmtCommand::ResetNode, 1).await.unwrap();
    wait(5).await;
    assert_eq!(s.m.read_i32(1, 0x6081, 0).await.unwrap(), 1000);
    assert_eq!(s.m.read_i32(1, 0x2210, 1).await.unwrap(), 1024);
}

/// CiA 301 §7.2.8.3.2.2 (heartbeat consumer 0x1016) and the EPOS2 error table: a master whose
/// heartbeat stops while the power stage is on raises EMCY 0x8130 ("life guard error or
/// heartbeat error") and the drive goes to FAULT by itself, its error code (0x603F, CiA 402)
/// and error history (0x1003, CiA 301 §7.5.2.3) telling why. A fault reset (controlword bit 7)
/// clears the fault and 0x603F but keeps the history; writing 0 to 0x1003:00 deletes it and any
/// other value is refused (0x06090030). Issue 23: what a restarted agent finds after a crash.
#[tokio::test(start_paused = true)]
async fn cia301_a_lost_master_heartbeat_faults_the_drive_with_emcy_0x8130_and_its_history() {
    let mut s = start_commissioned();
    wait(2).await;
    // Consume node 127's heartbeat with a 100 ms consumer time.
    let hb = (127u32 << 16) | 100;
    s.m.sdo_write(1, 0x1016, 1, &hb.to_le_bytes())
        .await
        .unwrap();
    let beat = redres_canopen::heartbeat::frame(127, redres_canopen::nmt::NmtState::Operational);
    super::enable(&s.m, 1, 1).await;
    for _ in 0..10 {
        s.m.send(beat).await.unwrap();
        wait(20).await;
    }
    assert_eq!(
        super::statusword(&s.m, 1).await & 0x0008,
        0,
        "no fault while it beats"
    );
    // The master dies: no more heartbeats.
    let died = tokio::time::Instant::now();
    let at = loop {
        let r = s.ev.recv().await.unwrap();
        if let Ok(Some(e)) = redres_canopen::emcy::parse(&r.frame) {
            if e.code == 0x8130 {
                break r.at;
            }
        }
    };
    let after = at - died;
    assert!(
        after <= Duration::from_millis(100),
        "EMCY 0x8130 {after:?} after the last heartbeat"
    );
    assert_ne!(super::statusword(&s.m, 1).await & 0x0008, 0, "in FAULT");
    assert_eq!(s.m.read_u16(1, 0x603F, 0).await.unwrap(), 0x8130);
    assert_eq!(s.m.sdo_read(1, 0x1003, 0).await.unwrap(), vec![1]);
    assert_eq!(
        s.m.sdo_read(1, 0x1003, 1).await.unwrap(),
        0x8130u32.to_le_bytes().to_vec()
    );
    super::controlword(&s.m, 1, 0x0080).await;
    assert_eq!(super::statusword(&s.m, 1).await & 0x0008, 0, "reset");
    assert_eq!(s.m.read_u16(1, 0x603F, 0).await.unwrap(), 0);
    assert_eq!(
        s.m.sdo_read(1, 0x1003, 0).await.unwrap(),
        vec![1],
        "history kept"
    );
    let e = s.m.sdo_write(1, 0x1003, 0, &[1]).await.unwrap_err();
    assert_eq!(super::code(e), 0x0609_0030);
    s.m.sdo_write(1, 0x1003, 0, &[0]).await.unwrap();
    assert_eq!(s.m.sdo_read(1, 0x1003, 0).await.unwrap(), vec![0]);
}
