//! Connections that close without resetting what the peer has not read yet.
//!
//! When a server drops a TCP socket while bytes from the peer are still unread in
//! its receive buffer, or arrive afterwards, the kernel answers with a reset, and
//! the peer's kernel throws away whatever it had received and the peer's program had
//! not read yet. An HTTP/2 connection that ends after its last answer (a graceful
//! shutdown: GOAWAY, the streams in flight finish, the connection closes) is exactly
//! that case: while the client is still reading the end of a large answer it sends
//! WINDOW_UPDATEs, the server has already closed, and the client gets
//! "connection reset" instead of the answer's last frames (seen in
//! `tests/integration/lifecycle.rs`'s gRPC shutdown test, 2 runs of 3 with an 800-configuration
//! answer).
//!
//! [`Lingering`] wraps a connection: when the server drops it, the write side is
//! shut (the peer reads the end of the stream) and what the peer still sends is read
//! and discarded until it closes too, for at most [`LINGER`] — the lingering close
//! of nginx and Apache.

use std::io;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, ReadBuf};
use tokio::net::TcpStream;

/// Longest a dropped connection keeps reading what its peer still sends.
pub const LINGER: Duration = Duration::from_secs(2);

/// A TCP connection that lingers when dropped (see the module).
#[derive(Debug)]
pub struct Lingering {
    stream: Option<TcpStream>,
}

impl Lingering {
    pub fn new(stream: TcpStream) -> Self {
        Self {
            stream: Some(stream),
        }
    }

    fn stream(&mut self) -> io::Result<&mut TcpStream> {
        self.stream
            .as_mut()
            .ok_or_else(|| io::Error::from(io::ErrorKind::NotConnected))
    }

    /// The wrapped stream.
    pub fn get_ref(&self) -> Option<&TcpStream> {
        self.stream.as_ref()
    }
}

/// Shuts the write side, then reads and drops until the peer closes, an error, or
/// `limit`.
async fn linger(mut stream: TcpStream, limit: Duration) {
    let _ = tokio::time::timeout(limit, async {
        let _ = stream.shutdown().await;
        let mut scratch = [0u8; 4096];
        while let Ok(n) = stream.read(&mut scratch).await {
            if n == 0 {
                break;
            }
        }
    })
    .await;
}

impl Drop for Lingering {
    fn drop(&mut self) {
        if let Some(stream) = self.stream.take()
            && let Ok(rt) = tokio::runtime::Handle::try_current()
        {
            rt.spawn(linger(stream, LINGER));
        }
    }
}

impl AsyncRead for Lingering {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        match self.get_mut().stream() {
            Ok(s) => Pin::new(s).poll_read(cx, buf),
            Err(e) => Poll::Ready(Err(e)),
        }
    }
}

impl AsyncWrite for Lingering {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        match self.get_mut().stream() {
            Ok(s) => Pin::new(s).poll_write(cx, buf),
            Err(e) => Poll::Ready(Err(e)),
        }
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        match self.get_mut().stream() {
            Ok(s) => Pin::new(s).poll_write_vectored(cx, bufs),
            Err(e) => Poll::Ready(Err(e)),
        }
    }

    fn is_write_vectored(&self) -> bool {
        self.stream.as_ref().is_some_and(|s| s.is_write_vectored())
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        match self.get_mut().stream() {
            Ok(s) => Pin::new(s).poll_flush(cx),
            Err(e) => Poll::Ready(Err(e)),
        }
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        match self.get_mut().stream() {
            Ok(s) => Pin::new(s).poll_shutdown(cx),
            Err(e) => Poll::Ready(Err(e)),
        }
    }
}

impl tonic::transport::server::Connected for Lingering {
    type ConnectInfo = tonic::transport::server::TcpConnectInfo;

    fn connect_info(&self) -> Self::ConnectInfo {
        match &self.stream {
            Some(s) => s.connect_info(),
            None => tonic::transport::server::TcpConnectInfo {
                local_addr: None,
                remote_addr: None,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::net::TcpListener;

    const ANSWER: usize = 8 * 1024 * 1024;

    /// The server writes a large answer and drops the connection at once, with a
    /// byte of the peer unread and much of the answer still in its send buffer (the
    /// peer reads slowly): a plain socket resets, and what was not sent yet is lost;
    /// a lingering one sends the answer to its end. Returns what the peer read.
    async fn peer_reads_answer(lingering: bool) -> io::Result<usize> {
        let listener = TcpListener::bind("127.0.0.1:0").await?;
        let addr = listener.local_addr()?;
        let server = tokio::spawn(async move {
            let (mut s, _) = listener.accept().await.expect("accept");
            s.write_all(&vec![7u8; ANSWER]).await.expect("answer");
            if lingering {
                drop(Lingering::new(s));
            } else {
                drop(s);
            }
        });
        let mut c = TcpStream::connect(addr).await?;
        c.write_all(b"window update").await?; // never read by the server
        let mut got = 0;
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            let n = c.read(&mut buf).await?;
            if n == 0 {
                break;
            }
            got += n;
            tokio::time::sleep(Duration::from_micros(200)).await;
        }
        server.await.expect("server");
        Ok(got)
    }

    #[tokio::test]
    async fn a_lingering_close_lets_the_peer_read_everything() {
        let got = peer_reads_answer(true).await.expect("no reset");
        assert_eq!(got, ANSWER);
    }

    #[tokio::test]
    async fn a_plain_close_with_unread_bytes_resets_the_peer() {
        // The case the wrapper exists for (if this ever stops failing, the kernel
        // changed and the wrapper may no longer be needed).
        let r = peer_reads_answer(false).await;
        assert!(r.as_ref().map_or(true, |&got| got < ANSWER), "{r:?}");
    }

    #[tokio::test]
    async fn lingering_gives_up_after_its_limit() {
        let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let addr = listener.local_addr().expect("addr");
        let _client = TcpStream::connect(addr).await.expect("connect"); // never closes
        let (s, _) = listener.accept().await.expect("accept");
        let t = std::time::Instant::now();
        linger(s, Duration::from_millis(50)).await;
        assert!(t.elapsed() < Duration::from_secs(2));
    }
}
