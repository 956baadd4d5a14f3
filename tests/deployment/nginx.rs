//! nginx for the replicas' tests, with the documented configuration (`deploy/nginx.conf`) as
//! it is but for what a test must change: its upstream servers become the replicas' loopback
//! ports, its listen address a free loopback port, and its pid file, logs and temporary files
//! go to a folder of its own. Run in the foreground (`daemon off`) as a child process, stopped
//! (SIGTERM, then waited for) on drop, so also when a test panics. Without nginx a test is
//! skipped with a message, unless `GRASPLAB_REQUIRE_NGINX=1` (the README's test command sets
//! it and installs Debian's `nginx` when missing): then it fails.

use std::fmt::Write as _;
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{TempDir, repo};

/// The upstream server lines of `deploy/nginx.conf`, each `server <host>:8080 <options>;`.
const UPSTREAM_PREFIX: &str = "        server grasplab-";
/// Its listen line.
const LISTEN: &str = "        listen 8080;";

/// A running nginx; stopped on drop.
pub struct Nginx {
    child: Child,
    dir: TempDir,
    /// Its port on 127.0.0.1.
    pub port: u16,
}

/// The nginx binary, if installed.
fn binary() -> Option<PathBuf> {
    ["/usr/sbin/nginx", "/usr/local/sbin/nginx", "/usr/bin/nginx"]
        .into_iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

/// `deploy/nginx.conf` with the upstream servers on `upstreams`, listening on `port`, its
/// files under `dir`.
pub fn configuration(upstreams: &[u16], port: u16, dir: &std::path::Path) -> String {
    let documented = std::fs::read_to_string(repo().join("deploy/nginx.conf"))
        .unwrap_or_else(|e| panic!("deploy/nginx.conf: {e}"));
    let mut out = format!(
        "pid {0}/nginx.pid;\nerror_log {0}/error.log warn;\n",
        dir.display()
    );
    let (mut servers, mut listens, mut https) = (0, 0, 0);
    for line in documented.lines() {
        if let Some(rest) = line.strip_prefix(UPSTREAM_PREFIX) {
            // `1:8080 max_fails=1 fail_timeout=2s;` → the options after the address.
            let options = rest.split_once(' ').map_or(";", |(_, o)| o);
            if servers == 0 {
                for p in upstreams {
                    let _ = writeln!(out, "        server 127.0.0.1:{p} {options}");
                }
            }
            servers += 1;
        } else if line == LISTEN {
            let _ = writeln!(out, "        listen 127.0.0.1:{port};");
            listens += 1;
        } else if line == "http {" {
            out.push_str("http {\n    access_log off;\n");
            for kind in ["client_body", "proxy", "fastcgi", "uwsgi", "scgi"] {
                let _ = writeln!(out, "    {kind}_temp_path {}/tmp/{kind};", dir.display());
            }
            https += 1;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(
        servers >= 1 && listens == 1 && https == 1,
        "deploy/nginx.conf no longer has the lines this test replaces \
         ({UPSTREAM_PREFIX:?}…: {servers}, {LISTEN:?}: {listens}, \"http {{\": {https})"
    );
    out
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_or_else(|e| panic!("no free port: {e}"), |a| a.port())
}

impl Nginx {
    /// nginx in front of the replicas on `upstreams`; `None` (with a message) when nginx is
    /// not installed and not required. Returns once it accepts connections.
    pub fn start(upstreams: &[u16]) -> Option<Self> {
        let Some(bin) = binary() else {
            assert!(
                std::env::var("GRASPLAB_REQUIRE_NGINX").as_deref() != Ok("1"),
                "GRASPLAB_REQUIRE_NGINX=1 but no nginx (apt-get install nginx)"
            );
            eprintln!("skipped: nginx is not installed (apt-get install nginx)");
            return None;
        };
        let dir = TempDir::new("nginx");
        for kind in ["client_body", "proxy", "fastcgi", "uwsgi", "scgi"] {
            let tmp = dir.path().join("tmp").join(kind);
            std::fs::create_dir_all(&tmp).unwrap_or_else(|e| panic!("{}: {e}", tmp.display()));
        }
        // nginx's workers drop root for `nobody`: let them write their temporary files.
        let ok = Command::new("chmod")
            .args(["-R", "a+rwx"])
            .arg(dir.path().join("tmp"))
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "chmod the nginx temporary folders");
        let port = free_port();
        let conf = dir.path().join("nginx.conf");
        std::fs::write(&conf, configuration(upstreams, port, dir.path()))
            .unwrap_or_else(|e| panic!("{}: {e}", conf.display()));
        let child = Command::new(bin)
            .arg("-p")
            .arg(dir.path())
            .arg("-e")
            .arg(dir.path().join("error.log"))
            .arg("-c")
            .arg(&conf)
            .args(["-g", "daemon off;"])
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("start nginx: {e}"));
        let nginx = Self { child, dir, port };
        let deadline = Instant::now() + Duration::from_secs(10);
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                Instant::now() < deadline,
                "nginx does not listen on {port}: {}",
                nginx.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        Some(nginx)
    }

    /// The base URL, without a trailing slash.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}", self.port)
    }

    /// Its error log so far.
    pub fn log(&self) -> String {
        std::fs::read_to_string(self.dir.path().join("error.log")).unwrap_or_default()
    }
}

impl Drop for Nginx {
    fn drop(&mut self) {
        let pid = self.child.id().to_string();
        let _ = Command::new("kill").args(["-TERM", &pid]).status();
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
