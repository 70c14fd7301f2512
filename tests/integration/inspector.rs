//! The web inspector's page and assets over a real socket: `GET /` is the HTML page,
//! every asset it references is served from the binary with its content type and a
//! cache header, and nothing is loaded from elsewhere (no CDN). The page itself runs
//! in a real Chromium in `tests/browser/run.sh`.

use crate::common;

use kinserve::service::Limits;

struct Asset {
    status: u16,
    content_type: String,
    cache_control: String,
    body: String,
}

async fn get(base: &str, path: &str) -> Asset {
    let r = reqwest::get(format!("{base}{path}")).await.expect("send");
    let header = |name: reqwest::header::HeaderName| {
        r.headers()
            .get(name)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string()
    };
    let content_type = header(reqwest::header::CONTENT_TYPE);
    let cache_control = header(reqwest::header::CACHE_CONTROL);
    let status = r.status().as_u16();
    Asset {
        status,
        content_type,
        cache_control,
        body: r.text().await.expect("text"),
    }
}

/// The values of `attr="/…"` in an HTML document.
fn local_refs(html: &str, attr: &str) -> Vec<String> {
    let pat = format!("{attr}=\"");
    html.match_indices(&pat)
        .filter_map(|(i, _)| {
            let rest = &html[i + pat.len()..];
            let end = rest.find('"')?;
            Some(rest[..end].to_string())
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_and_its_assets_are_served_from_the_binary() {
    let (base, _stop) = common::start_http(Limits::default(), None, true).await;

    let page = get(&base, "/").await;
    assert_eq!(page.status, 200, "{}", page.body);
    assert_eq!(page.content_type, "text/html; charset=utf-8");
    assert!(
        page.cache_control.contains("max-age"),
        "{}",
        page.cache_control
    );
    assert!(
        page.body.starts_with("<!doctype html>"),
        "{}",
        &page.body[..80]
    );
    for id in [
        "id=\"robot\"",
        "id=\"joints\"",
        "id=\"view\"",
        "id=\"pose\"",
        "id=\"jacobian\"",
        "id=\"singular-warning\"",
        "id=\"heatmap\"",
    ] {
        assert!(page.body.contains(id), "the page has no {id}");
    }

    let scripts = local_refs(&page.body, "src");
    let links = local_refs(&page.body, "href");
    assert_eq!(scripts, ["/inspector/app.js"]);
    assert!(
        links.contains(&"/inspector/style.css".to_string()),
        "{links:?}"
    );
    let expected = [
        ("/inspector/app.js", "text/javascript; charset=utf-8"),
        ("/inspector/style.css", "text/css; charset=utf-8"),
    ];
    for (path, content_type) in expected {
        let a = get(&base, path).await;
        assert_eq!(a.status, 200, "{path}: {}", a.body);
        assert_eq!(a.content_type, content_type, "{path}");
        assert!(a.cache_control.contains("max-age"), "{path}");
        assert!(a.body.len() > 1000, "{path}: {} bytes", a.body.len());
    }
    let js = get(&base, "/inspector/app.js").await.body;
    for endpoint in ["/v1/robots", "/compute", "/singularity", "/fk"] {
        assert!(js.contains(endpoint), "app.js does not call {endpoint}");
    }

    // Everything is local: no absolute URL in the page or its assets (no CDN).
    for (what, text) in [("index.html", &page.body), ("app.js", &js)] {
        for scheme in ["http://", "https://", "//cdn"] {
            assert!(!text.contains(scheme), "{what} refers to `{scheme}…`");
        }
    }
    for r in scripts.iter().chain(&links) {
        assert!(r.starts_with('/') || r.starts_with("data:"), "{r}");
    }

    // Other methods and unknown assets are the API's usual errors.
    let client = reqwest::Client::new();
    let r = client.post(format!("{base}/")).send().await.expect("send");
    assert_eq!(r.status().as_u16(), 405);
    let a = get(&base, "/inspector/nothing.js").await;
    assert_eq!(a.status, 404);
    assert!(a.body.contains("not_found"), "{}", a.body);
}
