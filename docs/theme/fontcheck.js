// Records on the page whether the self-hosted KaTeX fonts were actually loaded by the browser, so that a
// headless check (tests/book.rs) can read it from the rendered DOM: <html data-katex-fonts="...">.
(function () {
    if (!document.fonts || !document.fonts.ready) { return; }
    document.fonts.ready.then(function () {
        var loaded = [];
        document.fonts.forEach(function (f) {
            if (f.status === "loaded" && f.family.indexOf("KaTeX") >= 0) { loaded.push(f.family.replace(/"/g, "")); }
        });
        document.documentElement.setAttribute("data-katex-fonts", loaded.length ? loaded.sort().join(",") : "none");
    });
})();
