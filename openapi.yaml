openapi: 3.0.3
info:
  title: zonoplan
  version: "1.0.0"
paths: {}
