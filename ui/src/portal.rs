//! Whether the native file dialog can answer: on Linux `rfd` goes through the
//! XDG desktop portal, and without one it silently returns nothing.

/// Decides, per call, whether the native file dialog can be used; `false` means
/// the app should draw [`crate::file_dialog::FileDialog`] instead.
///
/// The environment variable `TELLIGRAM_FILE_DIALOG` forces the choice:
/// `builtin` answers `false`, `portal` answers `true`; anything else is ignored.
///
/// On Linux, without an override: `false` when there is no session bus
/// (`DBUS_SESSION_BUS_ADDRESS` unset and no `$XDG_RUNTIME_DIR/bus` socket);
/// otherwise the session bus is asked, within about 300 ms, whether
/// `org.freedesktop.portal.Desktop` has an owner or can be activated, and the
/// portal whether it implements `org.freedesktop.portal.FileChooser` (a portal
/// without a backend for it leaves `rfd` just as silent). Any error or a late
/// answer is `false`. Other systems have native dialogs: `true`.
pub fn portal_available() -> bool {
    match std::env::var("TELLIGRAM_FILE_DIALOG").as_deref() {
        Ok("builtin") => false,
        Ok("portal") => true,
        _ => native_dialog_answers(),
    }
}

#[cfg(not(target_os = "linux"))]
fn native_dialog_answers() -> bool {
    true
}

#[cfg(target_os = "linux")]
fn native_dialog_answers() -> bool {
    linux::session_bus_exists() && linux::ask_bus(std::time::Duration::from_millis(300))
}

#[cfg(target_os = "linux")]
mod linux {
    use std::path::PathBuf;
    use std::sync::mpsc;
    use std::time::Duration;

    use zbus::blocking::Connection;

    const PORTAL: &str = "org.freedesktop.portal.Desktop";

    pub(super) fn session_bus_exists() -> bool {
        std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some_and(|a| !a.is_empty())
            || std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|dir| PathBuf::from(dir).join("bus").exists())
    }

    /// Asks on a named thread, so a bus that never answers costs `timeout`, not a hang;
    /// such a thread is left to finish on its own.
    pub(super) fn ask_bus(timeout: Duration) -> bool {
        let (tx, rx) = mpsc::channel();
        let spawned = std::thread::Builder::new()
            .name("portal-probe".to_owned())
            .spawn(move || {
                // The receiver may have given up already; nothing to do then.
                let _ = tx.send(portal_answers(timeout).unwrap_or(false));
            });
        spawned.is_ok() && rx.recv_timeout(timeout).unwrap_or(false)
    }

    fn portal_answers(timeout: Duration) -> zbus::Result<bool> {
        let conn = zbus::blocking::connection::Builder::session()?
            .method_timeout(timeout)
            .build()?;
        let owned: bool = ask_bus_daemon(&conn, "NameHasOwner", &(PORTAL,))?;
        let known = owned
            || ask_bus_daemon::<_, Vec<String>>(&conn, "ListActivatableNames", &())?
                .iter()
                .any(|n| n == PORTAL);
        Ok(known && file_chooser_answers(&conn))
    }

    fn ask_bus_daemon<B, R>(conn: &Connection, method: &str, body: &B) -> zbus::Result<R>
    where
        B: serde::Serialize + zbus::zvariant::DynamicType,
        R: for<'d> zbus::zvariant::DynamicDeserialize<'d>,
    {
        let bus = "org.freedesktop.DBus";
        conn.call_method(Some(bus), "/org/freedesktop/DBus", Some(bus), method, body)?
            .body()
            .deserialize()
    }

    /// The portal's FileChooser interface answers for its `version` property.
    fn file_chooser_answers(conn: &Connection) -> bool {
        conn.call_method(
            Some(PORTAL),
            "/org/freedesktop/portal/desktop",
            Some("org.freedesktop.DBus.Properties"),
            "Get",
            &("org.freedesktop.portal.FileChooser", "version"),
        )
        .is_ok()
    }
}
