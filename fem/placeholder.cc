namespace meniscus::fem {}
