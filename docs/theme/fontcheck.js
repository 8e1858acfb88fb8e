// Records on the page, for the headless check in tests/book.rs (read from the rendered DOM):
//   <html data-katex-fonts="...">     the KaTeX font families the browser actually loaded (self-hosted);
//   <html data-katex-overflow="N">    how many display formulas are wider than the text column.
(function () {
    if (!document.fonts || !document.fonts.ready) { return; }
    document.fonts.ready.then(function () {
        var loaded = [];
        document.fonts.forEach(function (f) {
            if (f.status === "loaded" && f.family.indexOf("KaTeX") >= 0) { loaded.push(f.family.replace(/"/g, "")); }
        });
        var root = document.documentElement;
        root.setAttribute("data-katex-fonts", loaded.length ? loaded.sort().join(",") : "none");
        var wide = 0;
        document.querySelectorAll("main .katex-display").forEach(function (d) {
            var k = d.querySelector(".katex");
            if (k && k.scrollWidth > d.clientWidth + 1) { wide += 1; }
        });
        root.setAttribute("data-katex-overflow", String(wide));
    });
})();
